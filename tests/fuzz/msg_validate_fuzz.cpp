// libFuzzer harness: msg::Validate / ValidateEnvelope of every message type a service receives,
// on samples filled from arbitrary bytes (the first byte picks the type). Enum fields are kept
// within their C++ enumeration's range (what the DDS deserializer can deliver), which still
// covers unknown values. Checks: no crash, the verdict names a field exactly when it is a
// fault, and an accepted sample has what its receivers rely on (counts within the arrays,
// names present, finite numbers where the header promises them).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "derivlab/msg/validate.h"
#include "fuzz_support.h"

namespace {

using namespace derivlab::msg;
using derivlab::fuzz::Fail;

template <class T>
T Fill(const std::uint8_t* data, std::size_t size) {
  T t;
  std::memset(&t, 0, sizeof t);
  std::memcpy(&t, data, std::min(size, sizeof t));
  return t;
}
// An enum field's bytes reduced to the range of its C++ enumeration, 0..mask (the smallest
// all-ones mask above its largest value), which still holds unknown values.
template <class E>
void Clamp(E& e, std::uint32_t mask) {
  std::uint32_t v;
  std::memcpy(&v, &e, sizeof v);
  v &= mask;
  std::memcpy(&e, &v, sizeof v);
}

void Check(const SampleCheck& c, const char* type) {
  if (c.field == nullptr) Fail(std::string(type) + ": null field");
  if (c.ok() != (c.field[0] == '\0')) Fail(std::string(type) + ": field and fault disagree");
}

void Require(bool ok, const char* what) {
  if (!ok) Fail(std::string("accepted sample breaks its contract: ") + what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t type = data[0] % 9;
  ++data;
  --size;
  switch (type) {
    case 0:
    case 1: {
      auto m = Fill<derivlab_msg_Measurement>(data, size);
      const SampleCheck c = type == 0 ? Validate(m) : ValidateEnvelope(m);
      Check(c, "Measurement");
      if (c.ok()) {
        Require(m.count <= derivlab_msg_MAX_CHANNELS, "Measurement.count");
        Require(std::isfinite(m.t_s) && m.t_s >= 0 && m.ts_s > 0, "Measurement times");
        for (int i = 0; i < m.count; ++i) {
          Require(!GetName(m.channels[i].name).empty(), "Measurement channel name");
          if (type == 0) Require(std::isfinite(m.channels[i].value), "Measurement value");
        }
      }
      break;
    }
    case 2: {
      auto g = Fill<derivlab_msg_GroundTruth>(data, size);
      const SampleCheck c = Validate(g);
      Check(c, "GroundTruth");
      if (c.ok()) {
        Require(g.count <= derivlab_msg_MAX_CHANNELS, "GroundTruth.count");
        for (int i = 0; i < g.count; ++i)
          Require(g.channels[i].count <= derivlab_msg_MAX_TRUTH_DERIV + 1, "TruthChannel.count");
      }
      break;
    }
    case 3: {
      auto e = Fill<derivlab_msg_Estimate>(data, size);
      Clamp(e.status, 3);
      Clamp(e.reject_reason, 7);
      Clamp(e.family, 7);
      const SampleCheck c = Validate(e);
      Check(c, "Estimate");
      if (c.ok()) {
        Require(e.order <= derivlab_msg_MAX_ORDER && e.deriv <= e.order, "Estimate order");
        if (e.status == derivlab_msg_ESTIMATE_READY || e.status == derivlab_msg_ESTIMATE_DEGRADED) {
          for (int k = 0; k <= e.order; ++k) Require(std::isfinite(e.d[k]), "Estimate.d");
        }
      }
      break;
    }
    case 4: {
      auto r = Fill<derivlab_msg_EstimatorControl>(data, size);
      Clamp(r.action, 3);
      const SampleCheck c = Validate(r);
      Check(c, "EstimatorControl");
      if (c.ok()) {
        Require(r.deriv >= -1 && r.deriv <= derivlab_msg_MAX_ORDER, "EstimatorControl.deriv");
        Require(r.order >= -1 && r.order <= derivlab_msg_MAX_ORDER, "EstimatorControl.order");
        Require(std::isfinite(r.window_s), "EstimatorControl.window_s");
      }
      break;
    }
    case 5:
    case 6: {
      auto m = Fill<derivlab_msg_ControlCommand>(data, size);
      Clamp(m.mode, 7);
      const SampleCheck c = type == 5 ? Validate(m) : ValidateEnvelope(m);
      Check(c, "ControlCommand");
      if (c.ok() && type == 5) Require(std::isfinite(m.u) && std::isfinite(m.u_dot), "ControlCommand.u");
      break;
    }
    case 7: {
      auto f = Fill<derivlab_msg_FaultReport>(data, size);
      Clamp(f.kind, 3);
      const SampleCheck c = Validate(f);
      Check(c, "FaultReport");
      if (c.ok()) Require(std::isfinite(f.decision_t_s), "FaultReport.decision_t_s");
      break;
    }
    default: {
      auto h = Fill<derivlab_msg_ServiceHealth>(data, size);
      Clamp(h.state, 3);
      const SampleCheck c = Validate(h);
      Check(c, "ServiceHealth");
      if (c.ok()) Require(std::isfinite(h.uptime_s) && h.uptime_s >= 0, "ServiceHealth.uptime_s");
      break;
    }
  }
  return 0;
}

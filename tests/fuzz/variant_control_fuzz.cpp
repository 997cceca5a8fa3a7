// libFuzzer harness: derivlab-estimator's handling of estimator-control requests
// (ApplyControl, services/estimator/control_request.h) on a variant bank that is fed
// measurements in between, as the node does: any sequence of ADD, CHANGE and REMOVE with any
// ids, channels, designs, evaluation points, families and parameters; requests that
// msg::Validate refuses are dropped, as the node drops them. Checks: no crash or escaping
// exception, a refused request leaves the bank as it was, an accepted ADD hosts the variant
// and an accepted REMOVE no longer does, and every measurement yields one output per variant.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "control_request.h"
#include "derivlab/msg/validate.h"
#include "fuzz_support.h"

namespace {

using namespace derivlab;
using derivlab::fuzz::Fail;

constexpr double kTs = 0.01;

template <std::size_t N>
void SetText(char (&field)[N], FuzzedDataProvider& p, std::initializer_list<const char*> usual) {
  const std::size_t pick = p.ConsumeIntegralInRange<std::size_t>(0, usual.size());
  if (pick < usual.size()) {
    msg::SetName(field, usual.begin()[pick]);
  } else {
    msg::SetName(field, p.ConsumeRandomLengthString(N));
  }
}

double ConsumeNumber(FuzzedDataProvider& p, std::initializer_list<double> usual) {
  const std::size_t pick = p.ConsumeIntegralInRange<std::size_t>(0, usual.size());
  if (pick < usual.size()) return usual.begin()[pick];
  return p.ConsumeFloatingPoint<double>();
}

derivlab_msg_EstimatorControl ConsumeRequest(FuzzedDataProvider& p, std::uint32_t request_id) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  derivlab_msg_EstimatorControl c{};
  c.request_id = request_id;
  c.action = static_cast<derivlab_msg_ControlAction>(p.ConsumeIntegralInRange(0, 3));
  SetText(c.variant_id, p, {"m1", "m2", "m3"});
  SetText(c.estimator, p, {"", "est", "other"});
  SetText(c.channel, p, {"x1", "x2", "", "nope"});
  c.deriv = p.ConsumeIntegralInRange(-2, 8);
  c.order = p.ConsumeIntegralInRange(-2, 8);
  c.window_s = ConsumeNumber(p, {0.0, 0.05, 0.1, 0.055, 0.01, -1.0, kNaN, 1e3, 1e-9});
  SetText(c.at, p, {"", "end", "center", "0.02", "-1", "1e300", "nan"});
  SetText(c.family, p, {"", "ls", "jacobi", "kalman", "levant", "butterworth"});
  c.params_given = p.ConsumeBool() ? p.ConsumeIntegral<std::uint32_t>()
                                   : p.ConsumeIntegralInRange<std::uint32_t>(0, 0x1FF);
  c.params.alpha = ConsumeNumber(p, {0.0, 1.0, -1.0, 0.5});
  c.params.beta = ConsumeNumber(p, {0.0, 1.0, -1.0, 2.0});
  c.params.chain_order = p.ConsumeIntegralInRange(-1, 9);
  c.params.q = ConsumeNumber(p, {1e4, 0.0, -1.0, 1e300});
  c.params.r_var = ConsumeNumber(p, {1e-4, 0.0, -1.0, 1e-300});
  c.params.levant_order = p.ConsumeIntegralInRange(-1, 9);
  c.params.lipschitz = ConsumeNumber(p, {10.0, 0.0, -1.0, 1e12});
  c.params.filter_order = p.ConsumeIntegralInRange(-1, 12);
  c.params.cutoff_hz = ConsumeNumber(p, {5.0, 0.0, 49.0, 50.0, 1e6});
  return c;
}

// The bank as a request sees it: ids with their descriptions.
std::vector<std::string> Snapshot(const estimator::VariantBank& bank) {
  std::vector<std::string> out;
  for (const auto& id : bank.Ids()) {
    const estimator::VariantSpec* s = bank.Target(id);
    if (s == nullptr) Fail("an id without a spec: " + id);
    out.push_back(estimator_service::DescribeVariant(*s, kTs));
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider p(data, size);
  estimator::VariantBank bank(kTs, 0.01, 0.2);
  std::set<std::string, std::less<>> known;
  if (p.ConsumeBool()) known = {"x1", "x2"};
  const estimator_service::ControlContext context{"est", "chen", kTs, known};
  std::vector<estimator::VariantOutput> outputs;
  double t = 0;
  std::uint64_t seq = 0;
  std::uint32_t request_id = 0;
  for (int step = 0; step < 400 && p.remaining_bytes() > 0; ++step) {
    if (p.ConsumeIntegralInRange(0, 3) == 0) {
      const derivlab_msg_EstimatorControl c = ConsumeRequest(p, ++request_id);
      if (!msg::Validate(c).ok()) continue;
      const std::vector<std::string> before = Snapshot(bank);
      const estimator_service::ControlOutcome o = estimator_service::ApplyControl(bank, c, context);
      const std::string id(msg::GetName(c.variant_id));
      if (!o.for_me || !o.refusal.empty()) {
        if (Snapshot(bank) != before) Fail("a refused or foreign request changed the bank");
        if (o.unknown_channel && o.refusal.empty()) Fail("an unknown channel without a refusal");
        continue;
      }
      if (c.action == derivlab_msg_CONTROL_ADD && !bank.Has(id)) Fail("an accepted ADD hosts no " + id);
      if (c.action == derivlab_msg_CONTROL_REMOVE && (bank.Has(id) || !o.removed))
        Fail("an accepted REMOVE left " + id);
    } else {
      // A measurement: mostly on the grid, sometimes repeated, late, missing a channel or NaN.
      const int kind = p.ConsumeIntegralInRange(0, 7);
      if (kind == 1) seq += 1 + p.ConsumeIntegralInRange(0, 20);  // lost samples
      if (kind != 2) ++seq;                                        // 2: a repeated number
      t = static_cast<double>(seq) * kTs;
      const double x1 = kind == 3 ? std::numeric_limits<double>::quiet_NaN()
                                  : p.ConsumeIntegral<std::int16_t>() * 1e-3;
      const double x2 = p.ConsumeIntegral<std::int16_t>() * 1e-3;
      const bool has_x2 = kind != 4;
      known.emplace("x1");
      if (has_x2) known.emplace("x2");
      outputs.clear();
      const estimator::SequenceCheck sc = bank.CheckSequence("chen", seq);
      if (sc.refusal != estimator::Refusal::kNone) {
        bank.RefuseAll(sc.refusal, outputs);
      } else {
        bank.Feed(t, [&](const std::string& channel) -> std::optional<double> {
          if (channel == "x1") return x1;
          if (channel == "x2" && has_x2) return x2;
          return std::nullopt;
        }, outputs);
      }
      if (outputs.size() != bank.size()) Fail("a measurement without one output per variant");
    }
  }
  return 0;
}

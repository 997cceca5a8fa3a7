#include "derivlab/msg/validate.h"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace derivlab::msg {
namespace {

constexpr SampleCheck kOk{};

template <std::size_t N>
bool Empty(const char (&name)[N]) noexcept {
  return name[0] == '\0';
}
bool Finite(double v) noexcept { return std::isfinite(v); }

// An enum field within [lo, hi], judged on its raw bytes: a sample may carry any 32-bit value,
// and loading one outside the C++ enumeration's range is undefined behaviour. Once in range,
// the field may be read as the enum.
template <class E>
bool InRange(const E& field, E lo, E hi) noexcept {
  static_assert(sizeof(E) == sizeof(std::int32_t));
  std::int32_t v;
  std::memcpy(&v, &field, sizeof v);
  return v >= static_cast<std::int32_t>(lo) && v <= static_cast<std::int32_t>(hi);
}

// A sample time: NaN/Inf -> kNonFinite; negative or beyond kMaxSampleTime_s -> kBadTime.
SampleCheck SampleTime(double t_s, const char* field) noexcept {
  if (!Finite(t_s)) return {SampleFault::kNonFinite, field};
  if (t_s < 0 || t_s > kMaxSampleTime_s) return {SampleFault::kBadTime, field};
  return kOk;
}
// A publication stamp: 0 = not stamped; negative -> kBadTime.
SampleCheck Stamp(long long ns, const char* field) noexcept {
  return ns < 0 ? SampleCheck{SampleFault::kBadTime, field} : kOk;
}
// A duration in (0, kMaxPeriod_s] (`zero_ok`: [0, ...]).
SampleCheck Period(double s, const char* field, bool zero_ok = false) noexcept {
  if (!Finite(s)) return {SampleFault::kNonFinite, field};
  if (zero_ok ? s < 0 : !(s > 0)) return {SampleFault::kBadTime, field};
  if (s > kMaxPeriod_s) return {SampleFault::kBadTime, field};
  return kOk;
}

}  // namespace

const char* ToString(SampleFault fault) noexcept {
  switch (fault) {
    case SampleFault::kNone: return "none";
    case SampleFault::kNonFinite: return "non-finite";
    case SampleFault::kBadTime: return "bad time";
    case SampleFault::kOutOfRange: return "out of range";
    case SampleFault::kUnknownId: return "unknown id";
  }
  return "?";
}

SampleCheck ValidateEnvelope(const derivlab_msg_Measurement& m, SampleClock clock) noexcept {
  if (Empty(m.source)) return {SampleFault::kUnknownId, "source"};
  if (m.count > derivlab_msg_MAX_CHANNELS) return {SampleFault::kOutOfRange, "count"};
  if (auto c = Period(m.ts_s, "ts_s"); !c.ok()) return c;
  if (auto c = SampleTime(m.t_s, "t_s"); !c.ok()) return c;
  // t_s = seq * ts_s (IDL); half a period of slack for rounding. A log keeps its own times.
  if (clock == SampleClock::kGrid && std::abs(m.t_s - static_cast<double>(m.seq) * m.ts_s) > 0.5 * m.ts_s)
    return {SampleFault::kBadTime, "t_s"};
  if (auto c = Stamp(m.pub_time_ns, "pub_time_ns"); !c.ok()) return c;
  for (int i = 0; i < m.count; ++i) {
    if (Empty(m.channels[i].name)) return {SampleFault::kUnknownId, "channels[].name"};
    for (int j = 0; j < i; ++j)
      if (GetName(m.channels[i].name) == GetName(m.channels[j].name))
        return {SampleFault::kOutOfRange, "channels[].name"};  // one name twice
  }
  return kOk;
}

SampleCheck Validate(const derivlab_msg_Measurement& m, SampleClock clock) noexcept {
  if (auto c = ValidateEnvelope(m, clock); !c.ok()) return c;
  for (int i = 0; i < m.count; ++i)
    if (!Finite(m.channels[i].value)) return {SampleFault::kNonFinite, "channels[].value"};
  return kOk;
}

SampleCheck Validate(const derivlab_msg_GroundTruth& g) noexcept {
  if (Empty(g.source)) return {SampleFault::kUnknownId, "source"};
  if (g.count > derivlab_msg_MAX_CHANNELS) return {SampleFault::kOutOfRange, "count"};
  if (auto c = SampleTime(g.t_s, "t_s"); !c.ok()) return c;
  if (auto c = Stamp(g.pub_time_ns, "pub_time_ns"); !c.ok()) return c;
  for (int i = 0; i < g.count; ++i) {
    const derivlab_msg_TruthChannel& ch = g.channels[i];
    if (Empty(ch.name)) return {SampleFault::kUnknownId, "channels[].name"};
    if (ch.count > derivlab_msg_MAX_TRUTH_DERIV + 1) return {SampleFault::kOutOfRange, "channels[].count"};
    for (int k = 0; k < ch.count; ++k)
      if (!Finite(ch.d[k])) return {SampleFault::kNonFinite, "channels[].d"};
  }
  return kOk;
}

SampleCheck Validate(const derivlab_msg_Estimate& e) noexcept {
  if (Empty(e.variant_id)) return {SampleFault::kUnknownId, "variant_id"};
  if (Empty(e.channel)) return {SampleFault::kUnknownId, "channel"};
  if (Empty(e.source)) return {SampleFault::kUnknownId, "source"};
  if (e.order > derivlab_msg_MAX_ORDER) return {SampleFault::kOutOfRange, "order"};
  if (e.deriv > e.order) return {SampleFault::kOutOfRange, "deriv"};
  if (!InRange(e.status, derivlab_msg_ESTIMATE_NOT_READY, derivlab_msg_ESTIMATE_REJECTED))
    return {SampleFault::kOutOfRange, "status"};
  if (!InRange(e.reject_reason, derivlab_msg_REJECT_NONE, derivlab_msg_REJECT_NO_CHANNEL))
    return {SampleFault::kOutOfRange, "reject_reason"};
  if (auto c = SampleTime(e.sample_t_s, "sample_t_s"); !c.ok()) return c;
  if (!InRange(e.family, derivlab_msg_FAMILY_LS, derivlab_msg_FAMILY_BUTTERWORTH))
    return {SampleFault::kOutOfRange, "family"};
  // A window belongs to the windowed families; the recursive ones publish window_s = 0.
  const bool windowed = e.family == derivlab_msg_FAMILY_LS || e.family == derivlab_msg_FAMILY_JACOBI;
  if (windowed || e.window_s != 0.0) {
    if (auto c = Period(e.window_s, "window_s"); !c.ok()) return c;
  }
  if (!Finite(e.eval_offset_s)) return {SampleFault::kNonFinite, "eval_offset_s"};
  // NaN: no prediction, which only Levant's (nonlinear) family has; an infinity is never meant.
  const bool predicted = e.family != derivlab_msg_FAMILY_LEVANT;
  if (predicted ? !Finite(e.predicted_delay_s) : std::isinf(e.predicted_delay_s))
    return {SampleFault::kNonFinite, "predicted_delay_s"};
  if (predicted ? !Finite(e.predicted_std) : std::isinf(e.predicted_std))
    return {SampleFault::kNonFinite, "predicted_std"};
  // The real-valued parameters of the family in use.
  const derivlab_msg_FamilyParams& p = e.params;
  switch (e.family) {
    case derivlab_msg_FAMILY_JACOBI:
      if (!Finite(p.alpha)) return {SampleFault::kNonFinite, "params.alpha"};
      if (!Finite(p.beta)) return {SampleFault::kNonFinite, "params.beta"};
      break;
    case derivlab_msg_FAMILY_KALMAN:
      if (!Finite(p.q)) return {SampleFault::kNonFinite, "params.q"};
      if (!Finite(p.r_var)) return {SampleFault::kNonFinite, "params.r_var"};
      break;
    case derivlab_msg_FAMILY_LEVANT:
      if (!Finite(p.lipschitz)) return {SampleFault::kNonFinite, "params.lipschitz"};
      break;
    case derivlab_msg_FAMILY_BUTTERWORTH:
      if (!Finite(p.cutoff_hz)) return {SampleFault::kNonFinite, "params.cutoff_hz"};
      break;
    default:
      break;
  }
  if (auto c = Stamp(e.source_pub_time_ns, "source_pub_time_ns"); !c.ok()) return c;
  if (auto c = Stamp(e.pub_time_ns, "pub_time_ns"); !c.ok()) return c;
  if (e.status == derivlab_msg_ESTIMATE_READY || e.status == derivlab_msg_ESTIMATE_DEGRADED) {
    if (!Finite(e.eval_t_s)) return {SampleFault::kNonFinite, "eval_t_s"};
    for (int k = 0; k <= e.order; ++k)
      if (!Finite(e.d[k])) return {SampleFault::kNonFinite, "d"};
    if (!Finite(e.value)) return {SampleFault::kNonFinite, "value"};
  }
  return kOk;
}

SampleCheck Validate(const derivlab_msg_EstimatorControl& c) noexcept {
  if (Empty(c.variant_id)) return {SampleFault::kUnknownId, "variant_id"};
  if (!InRange(c.action, derivlab_msg_CONTROL_ADD, derivlab_msg_CONTROL_REMOVE))
    return {SampleFault::kOutOfRange, "action"};
  if (c.action == derivlab_msg_CONTROL_ADD) {
    if (Empty(c.estimator)) return {SampleFault::kUnknownId, "estimator"};
    if (Empty(c.channel)) return {SampleFault::kUnknownId, "channel"};
  }
  if (c.deriv < -1 || c.deriv > derivlab_msg_MAX_ORDER) return {SampleFault::kOutOfRange, "deriv"};
  if (c.order < -1 || c.order > derivlab_msg_MAX_ORDER) return {SampleFault::kOutOfRange, "order"};
  if (!Finite(c.window_s)) return {SampleFault::kNonFinite, "window_s"};
  if (c.window_s > kMaxPeriod_s) return {SampleFault::kBadTime, "window_s"};
  if (auto s = Stamp(c.pub_time_ns, "pub_time_ns"); !s.ok()) return s;
  return kOk;
}

SampleCheck ValidateEnvelope(const derivlab_msg_ControlCommand& c) noexcept {
  if (Empty(c.source)) return {SampleFault::kUnknownId, "source"};
  if (Empty(c.plant)) return {SampleFault::kUnknownId, "plant"};
  if (!InRange(c.mode, derivlab_msg_MODE_IDLE, derivlab_msg_MODE_STOP)) return {SampleFault::kOutOfRange, "mode"};
  if (auto s = SampleTime(c.t_s, "t_s"); !s.ok()) return s;
  if (auto s = Stamp(c.pub_time_ns, "pub_time_ns"); !s.ok()) return s;
  return kOk;
}

SampleCheck Validate(const derivlab_msg_ControlCommand& c) noexcept {
  if (auto s = ValidateEnvelope(c); !s.ok()) return s;
  if (!Finite(c.u)) return {SampleFault::kNonFinite, "u"};
  if (!Finite(c.u_dot)) return {SampleFault::kNonFinite, "u_dot"};
  return kOk;
}

SampleCheck Validate(const derivlab_msg_FaultReport& r) noexcept {
  if (Empty(r.source)) return {SampleFault::kUnknownId, "source"};
  if (!InRange(r.kind, derivlab_msg_FAULT_NONE, derivlab_msg_FAULT_PHI_OFFSET))
    return {SampleFault::kOutOfRange, "kind"};
  if (r.kind != derivlab_msg_FAULT_NONE && !Finite(r.estimate)) return {SampleFault::kNonFinite, "estimate"};
  // Scenario time (plant time plus the controller's offset): it may be negative.
  if (!Finite(r.decision_t_s)) return {SampleFault::kNonFinite, "decision_t_s"};
  if (std::abs(r.decision_t_s) > kMaxSampleTime_s) return {SampleFault::kBadTime, "decision_t_s"};
  if (auto s = Stamp(r.pub_time_ns, "pub_time_ns"); !s.ok()) return s;
  return kOk;
}

SampleCheck Validate(const derivlab_msg_ServiceHealth& h) noexcept {
  if (Empty(h.service)) return {SampleFault::kUnknownId, "service"};
  if (Empty(h.kind)) return {SampleFault::kUnknownId, "kind"};
  if (!InRange(h.state, derivlab_msg_SERVICE_STARTING, derivlab_msg_SERVICE_STOPPING))
    return {SampleFault::kOutOfRange, "state"};
  if (!Finite(h.uptime_s)) return {SampleFault::kNonFinite, "uptime_s"};
  if (h.uptime_s < 0) return {SampleFault::kBadTime, "uptime_s"};
  if (auto s = Stamp(h.pub_time_ns, "pub_time_ns"); !s.ok()) return s;
  return kOk;
}

}  // namespace derivlab::msg

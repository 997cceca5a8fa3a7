#pragma once
/// @file
/// The checks every service runs on a DDS sample before it uses it: one function per message
/// type, each returning why the sample is unusable (a SampleFault) and which field says so.
/// A receiver counts a faulty sample by its reason (service::Service::Accept puts it in
/// ServiceHealth) and never uses it.
///
/// These checks need no state: they judge one sample on its own (finite numbers, times that a
/// lab can have, fields within their ranges, names present). What depends on the samples seen
/// before (duplicate or older sequence numbers, unknown variants, a channel the plant does not
/// publish) the receivers check with their own state (estimator::VariantBank::CheckSequence,
/// lab::StepJoiner) and count in the same health counters.
///
/// Times: sample times (t_s) are the plant's simulated time k*Ts from 0 and must lie in
/// [0, kMaxSampleTime_s]; a Measurement's t_s must be its seq*ts_s within half a period (so a
/// time that goes backwards while seq goes forwards is refused), unless its source plays a
/// recorded log (SampleClock::kLogged): a log's timestamps are its sensor's own, with jitter,
/// drift and gaps against the nominal Ts, and only their range is judged here (their order is
/// the estimator's, per sample); pub_time_ns fields must not be negative (0 = not stamped).

#include <cstdint>
#include <string_view>

#include "derivlab/msg/topics.h"

namespace derivlab::msg {

/// Why a sample is unusable; kNone when it is fine.
enum class SampleFault : std::uint8_t {
  kNone,        ///< usable
  kNonFinite,   ///< a NaN or infinite number (value, time, gain, ...)
  kBadTime,     ///< a negative, huge or inconsistent time (t_s not seq*ts_s, ts_s <= 0, ...)
  kOutOfRange,  ///< a count, order, derivative, enum value or other field outside its range
  kUnknownId,   ///< a required name or id is empty (or, judged by a receiver, unknown to it)
};

/// "none", "non-finite", "bad time", "out of range" or "unknown id".
const char* ToString(SampleFault fault) noexcept;

/// The verdict on one sample: the reason and the field that decided it ("" when fine), e.g.
/// {kNonFinite, "channels[2].value"}.
struct SampleCheck {
  SampleFault fault = SampleFault::kNone;
  const char* field = "";  ///< a static string naming the field (array fields: "channels[].value")
  bool ok() const noexcept { return fault == SampleFault::kNone; }
};

/// Latest sample time accepted, seconds (about 115 days of simulated time).
inline constexpr double kMaxSampleTime_s = 1e7;
/// Longest sampling period or window accepted, seconds.
inline constexpr double kMaxPeriod_s = 1e3;

/// How a source's sample times relate to its sample numbers.
enum class SampleClock : std::uint8_t {
  kGrid,    ///< a simulated plant: t_s = seq * ts_s (within half a period for rounding)
  kLogged,  ///< a recorded log: t_s is the log's own timestamp (seconds after its first one);
            ///< ts_s is the log's median spacing, which t_s need not follow
};

/// A Measurement's identity and timing: source non-empty; ts_s in (0, kMaxPeriod_s]; t_s in
/// [0, kMaxSampleTime_s] and, on a kGrid clock, within ts_s/2 of seq*ts_s; pub_time_ns >= 0;
/// count <= MAX_CHANNELS; every channel named, no name twice. The channel values are not
/// judged: a non-finite value is one channel's dropout, which a receiver may refuse per channel
/// (the estimator answers it with a REJECTED estimate for the variants on that channel).
SampleCheck ValidateEnvelope(const derivlab_msg_Measurement& m, SampleClock clock = SampleClock::kGrid) noexcept;
/// ValidateEnvelope(m, clock), then every channel value finite (kNonFinite, "channels[].value").
SampleCheck Validate(const derivlab_msg_Measurement& m, SampleClock clock = SampleClock::kGrid) noexcept;

/// source non-empty; t_s in [0, kMaxSampleTime_s]; pub_time_ns >= 0; count <= MAX_CHANNELS;
/// every channel named, with channels[i].count <= MAX_TRUTH_DERIV + 1 and d[0..count) finite.
SampleCheck Validate(const derivlab_msg_GroundTruth& g) noexcept;

/// variant_id, channel and source non-empty; deriv <= order <= MAX_ORDER; status and
/// reject_reason known enum values; sample_t_s in [0, kMaxSampleTime_s]; window_s in
/// (0, kMaxPeriod_s]; eval_offset_s, predicted_delay_s, predicted_std finite; times >= 0; a
/// READY or DEGRADED estimate has eval_t_s, d[0..order] and value finite.
SampleCheck Validate(const derivlab_msg_Estimate& e) noexcept;

/// variant_id non-empty; action a known ControlAction; ADD names its estimator and channel;
/// deriv and order in -1..MAX_ORDER; window_s finite and <= kMaxPeriod_s; pub_time_ns >= 0.
/// (Whether the design is valid, e.g. order below deriv, the estimator decides.)
SampleCheck Validate(const derivlab_msg_EstimatorControl& c) noexcept;

/// A ControlCommand's identity and timing: source and plant non-empty; mode a known
/// ControlMode; t_s in [0, kMaxSampleTime_s]; pub_time_ns >= 0. The input u, u_dot is not
/// judged (the plant in lockstep holds the cart still for a step whose input is not finite).
SampleCheck ValidateEnvelope(const derivlab_msg_ControlCommand& c) noexcept;
/// ValidateEnvelope(c), then u and u_dot finite (kNonFinite, "u" / "u_dot").
SampleCheck Validate(const derivlab_msg_ControlCommand& c) noexcept;

/// source non-empty; kind a known FaultKind; estimate finite unless kind is FAULT_NONE;
/// decision_t_s finite with |decision_t_s| <= kMaxSampleTime_s (scenario time: plant time plus
/// the diagnosis's time offset, negative before the offset's origin); pub_time_ns >= 0. (The residual statistics are
/// reported as computed, NaN included.)
SampleCheck Validate(const derivlab_msg_FaultReport& r) noexcept;

/// service and kind non-empty; state a known ServiceState; uptime_s finite and >= 0;
/// pub_time_ns >= 0.
SampleCheck Validate(const derivlab_msg_ServiceHealth& h) noexcept;

}  // namespace derivlab::msg

#pragma once
/// @file
/// A service's events (phase changes, fault decisions, backup switches, safe stops, rail hits,
/// its end): each is logged as the service always logged it AND published as a LabEvent on
/// "derivlab/lab_event" (EventQos: reliable, transient-local, keep-all), so that another
/// process learns what happened from the topic instead of from the log.

#include <cstdint>
#include <limits>
#include <string>

#include <spdlog/spdlog.h>

#include "derivlab/dds/topic.h"
#include "derivlab/msg/topics.h"
#include "derivlab/service/end_reason.h"
#include "derivlab/service/service.h"

namespace derivlab::service {

/// The fields of one LabEvent besides its source, number, text and stamp.
struct EventFields {
  derivlab_msg_LabEventKind kind = derivlab_msg_EVENT_FINISHED;
  double t_s = std::numeric_limits<double>::quiet_NaN();  ///< plant time (s) it refers to; NaN = none
  std::uint64_t step = 0;                                  ///< plant step it refers to
  derivlab_msg_ControlMode mode = derivlab_msg_MODE_IDLE;  ///< PHASE: the new mode
  derivlab_msg_FaultKind fault = derivlab_msg_FAULT_NONE;  ///< FAULT_REPORT: the fault
  double value = std::numeric_limits<double>::quiet_NaN(); ///< what the kind defines (idl/dds/lab_types.idl)
  std::int32_t code = 0;                                   ///< ENDED: exit code
};

/// Publishes the events of one service (source = the service's name), numbered 1, 2, 3, ...
/// Loop thread only (not thread-safe).
class EventWriter {
 public:
  /// Creates the LabEvent writer on the service's participant. Throws dds::DdsError.
  explicit EventWriter(Service& svc);

  /// Logs `text` at `level` with the service's logger, then publishes it with `fields`
  /// (`text` is cut to the IDL's 255 bytes on the topic; the log keeps all of it). A write that
  /// timed out in flow control is counted in the service's write_timeouts.
  void Publish(spdlog::level::level_enum level, const EventFields& fields, const std::string& text);

  /// How long a service waits at its end for its events to be acknowledged: long enough for a
  /// loaded machine (a reader that is alive acknowledges within milliseconds; only a dead one
  /// makes the wait last), since a reader that has not got them when the service exits never will.
  static constexpr double kEndAckTimeoutS = 10.0;
  /// The same wait when the service ends because a peer was lost (EndReason::kPeerLost): the
  /// lost peer's readers stay matched until its participant's lease expires and never
  /// acknowledge, so a longer wait would only delay the end; live readers ack within it.
  static constexpr double kLostPeerAckTimeoutS = 0.5;

  /// kLostPeerAckTimeoutS for kPeerLost, else kEndAckTimeoutS.
  static constexpr double EndAckTimeoutS(EndReason reason) noexcept {
    return reason == EndReason::kPeerLost ? kLostPeerAckTimeoutS : kEndAckTimeoutS;
  }

  /// Waits up to `timeout_s` until every matched reader acknowledged every event (call before
  /// the service ends, so a reader has the last ones). True when they did.
  bool WaitForAcks(double timeout_s = kEndAckTimeoutS) const { return writer_.WaitForAcks(timeout_s); }

  /// The service's last event: publishes EVENT_ENDED with `code` = ExitCode(reason) and the text
  /// "ended (<EndReasonName>): <why>" (logged at info for kCompleted, else at error; `t_s` the
  /// plant time it refers to, NaN = none), waits up to `ack_timeout_s` (negative: the whole
  /// EndAckTimeoutS(reason); a caller that already waited for another writer's acks passes what
  /// is left of it) for its readers to acknowledge every event, and returns the exit code:
  /// `return events_.Ended(reason, why);`.
  int Ended(EndReason reason, const std::string& why,
            double t_s = std::numeric_limits<double>::quiet_NaN(), double ack_timeout_s = -1.0);

  /// Events published so far.
  std::uint64_t published() const noexcept { return seq_; }

 private:
  Service& svc_;
  dds::Writer<derivlab_msg_LabEvent> writer_;
  std::uint64_t seq_ = 0;
};

}  // namespace derivlab::service

#pragma once
/// @file
/// The lab's events as a reader hears them: every LabEvent the services publish on
/// "derivlab/lab_event" (phase changes, fault decisions, backup switch, safe stop, rail hit, the
/// end of a run with its exit code and reason). What `derivlab lab events` prints, what the
/// scenario and the deployment test read instead of the services' logs.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"

namespace derivlab::lab {

/// One LabEvent as heard (the fields of idl/dds/lab_types.idl LabEvent).
struct HeardEvent {
  std::string source;                 ///< the service that published it
  std::uint64_t seq = 0;              ///< its event counter, from 1
  derivlab_msg_LabEventKind kind = derivlab_msg_EVENT_FINISHED;
  double t_s = 0.0;                   ///< plant time (s) it refers to; NaN when none
  std::uint64_t step = 0;             ///< plant step it refers to
  derivlab_msg_ControlMode mode = derivlab_msg_MODE_IDLE;  ///< PHASE: the new mode
  derivlab_msg_FaultKind fault = derivlab_msg_FAULT_NONE;  ///< FAULT_REPORT: the fault
  double value = 0.0;                 ///< what the kind defines; NaN when none
  std::int32_t code = 0;              ///< ENDED: the exit code
  std::string text;                   ///< the event in words
  std::int64_t pub_time_ns = 0;       ///< CLOCK_REALTIME at publication (ns)
};

/// The event of sample `e`.
HeardEvent FromMsg(const derivlab_msg_LabEvent& e);
/// "phase", "fault_report", "backup_switch", "safe_stop", "rail_hit", "estimates_skipped",
/// "finished", "ended"; "unknown" for a value outside the enum.
const char* EventKindName(derivlab_msg_LabEventKind kind);
/// One JSON object: source, seq, kind (by name), text, and the fields that kind defines
/// (t_s, step, mode and fault in words, value, code); non-finite numbers as null.
nlohmann::json ToJson(const HeardEvent& e);
/// One line: "controller #4 ended (code 0): finished in phase stabilise after 9101 commands".
std::string ToText(const HeardEvent& e);

/// Listens to the lab's events on one DDS domain. Events are transient-local: a watch started
/// after a service also gets that service's earlier events, as long as the service is running.
class EventWatch {
 public:
  /// Subscribes on `domain`. Throws dds::DdsError.
  explicit EventWatch(std::uint32_t domain);

  /// Waits up to `timeout_s` for events and returns those that arrived, in order (also kept in
  /// events()).
  std::vector<HeardEvent> Wait(double timeout_s);
  /// Every event heard so far.
  const std::vector<HeardEvent>& events() const noexcept { return events_; }
  /// The EVENT_ENDED of `source`, or nullptr while it has not ended.
  const HeardEvent* Ended(const std::string& source) const;

 private:
  dds::Participant participant_;
  dds::Reader<derivlab_msg_LabEvent> reader_;
  dds::WaitSet ws_;
  std::vector<HeardEvent> events_;
  std::vector<HeardEvent> fresh_;
};

}  // namespace derivlab::lab

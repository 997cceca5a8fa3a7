#include "derivlab/service/event_writer.h"

#include "derivlab/dds/qos.h"

namespace derivlab::service {

EventWriter::EventWriter(Service& svc) : svc_(svc), writer_(svc.participant(), dds::EventQos()) {}

void EventWriter::Publish(spdlog::level::level_enum level, const EventFields& f, const std::string& text) {
  svc_.log().log(level, "{}", text);
  derivlab_msg_LabEvent e{};
  msg::SetName(e.source, svc_.name());
  e.seq = ++seq_;
  e.kind = f.kind;
  e.t_s = f.t_s;
  e.step = f.step;
  e.mode = f.mode;
  e.fault = f.fault;
  e.value = f.value;
  e.code = f.code;
  msg::SetName(e.text, text);
  e.pub_time_ns = dds::WallTimeNs();
  if (!writer_.Write(e)) svc_.health().write_timeouts++;
}

int EventWriter::Ended(EndReason reason, const std::string& why, double t_s, double ack_timeout_s) {
  EventFields f{derivlab_msg_EVENT_ENDED};
  f.t_s = t_s;
  f.code = ExitCode(reason);
  Publish(reason == EndReason::kCompleted ? spdlog::level::info : spdlog::level::err, f,
          "ended (" + EndReasonName(f.code) + "): " + why);
  WaitForAcks(ack_timeout_s < 0 ? EndAckTimeoutS(reason) : ack_timeout_s);
  return f.code;
}

}  // namespace derivlab::service

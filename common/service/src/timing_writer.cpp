#include "derivlab/service/timing_writer.h"

#include "derivlab/dds/qos.h"

namespace derivlab::service {

TimingWriter::TimingWriter(Service& svc) : svc_(svc), writer_(svc.participant(), dds::EventQos()) {}

void TimingWriter::Publish(const monitor::TimingFigures& f) {
  svc_.log().info("{}", f.Summary());
  derivlab_msg_TimingStats t{};
  msg::SetName(t.source, svc_.name());
  msg::SetName(t.quantity, f.quantity);
  msg::SetName(t.unit, f.unit);
  t.count = f.count;
  t.p50 = f.p50;
  t.p90 = f.p90;
  t.p99 = f.p99;
  t.p999 = f.p999;
  t.max = f.max;
  t.steps_own = f.steps.own;
  t.steps_planned = f.steps.planned;
  t.steps_held = f.steps.held;
  t.steps_zero = f.steps.zero;
  t.pub_time_ns = dds::WallTimeNs();
  if (!writer_.Write(t)) svc_.health().write_timeouts++;
}

}  // namespace derivlab::service

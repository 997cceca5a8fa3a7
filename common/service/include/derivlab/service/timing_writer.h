#pragma once
/// @file
/// A service's timing figures (monitor::TimingFigures: the distribution of one quantity it
/// measured over its run), logged as one line and published once as a TimingStats on
/// "derivlab/timing" (EventQos: reliable, transient-local), so that the scenario reports them
/// from the topic. The quantities are named in idl/dds/lab_types.idl.

#include "derivlab/dds/topic.h"
#include "derivlab/monitor/timing_figures.h"
#include "derivlab/msg/topics.h"
#include "derivlab/service/service.h"

namespace derivlab::service {

/// Publishes the timing figures of one service (source = the service's name).
class TimingWriter {
 public:
  /// Creates the TimingStats writer on the service's participant. Throws dds::DdsError.
  explicit TimingWriter(Service& svc);
  /// Logs f.Summary() at info and publishes `f` (its source is the service's name); a write
  /// that timed out counts in the service's write_timeouts.
  void Publish(const monitor::TimingFigures& f);
  /// Waits up to `timeout_s` until every matched reader acknowledged (call before the end).
  bool WaitForAcks(double timeout_s) const { return writer_.WaitForAcks(timeout_s); }

 private:
  Service& svc_;
  dds::Writer<derivlab_msg_TimingStats> writer_;
};

}  // namespace derivlab::service

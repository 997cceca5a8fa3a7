#include "derivlab/dds/waitset.h"

#include <algorithm>
#include <array>

namespace derivlab::dds {

namespace {
constexpr dds_attach_t kStopTag = 0;  // handlers are tagged 1..N
}

WaitSet::WaitSet(const Participant& participant)
    : ws_(dds_create_waitset(participant.get()), "dds_create_waitset") {}

WaitSet::~WaitSet() {
  if (!ws_) return;
  for (dds_entity_t e : attached_) dds_waitset_detach(ws_.get(), e);
}

void WaitSet::Attach(dds_entity_t condition, std::function<void()> handler) {
  handlers_.push_back(std::move(handler));
  Check(dds_waitset_attach(ws_.get(), condition, static_cast<dds_attach_t>(handlers_.size())),
        "dds_waitset_attach");
  attached_.push_back(condition);
}

void WaitSet::AttachStop(const GuardCondition& stop) {
  Check(dds_waitset_attach(ws_.get(), stop.get(), kStopTag), "dds_waitset_attach(stop)");
  attached_.push_back(stop.get());
  stop_ = stop.get();
}

bool WaitSet::WaitOnce(double timeout_s) {
  std::array<dds_attach_t, 32> triggered{};
  const dds_return_t n =
      Check(dds_waitset_wait(ws_.get(), triggered.data(), triggered.size(), ToDuration(timeout_s)),
            "dds_waitset_wait");
  bool stop = false;
  for (int i = 0; i < std::min<int>(n, triggered.size()); ++i) {
    if (triggered[i] == kStopTag) {
      stop = true;
      continue;
    }
    const auto idx = static_cast<std::size_t>(triggered[i]) - 1;
    if (idx < handlers_.size() && handlers_[idx]) handlers_[idx]();
  }
  if (stop_ != 0 && !stop) {
    bool t = false;
    if (dds_read_guardcondition(stop_, &t) == DDS_RETCODE_OK && t) stop = true;
  }
  return !stop;
}

bool WaitSet::Run(double duration_s, double tick_period_s, const std::function<void()>& tick) {
  const dds_time_t start = dds_time();
  const dds_time_t end = duration_s > 0 ? start + ToDuration(duration_s) : DDS_NEVER;
  const dds_duration_t tick_ns = tick_period_s > 0 ? ToDuration(tick_period_s) : DDS_INFINITY;
  dds_time_t next_tick = tick_period_s > 0 ? start + tick_ns : DDS_NEVER;
  for (;;) {
    const dds_time_t now = dds_time();
    if (now >= end) return true;
    if (now >= next_tick) {
      if (tick) tick();
      next_tick += tick_ns;
      if (next_tick <= now) next_tick = now + tick_ns;
    }
    const dds_time_t wake = std::min(end, next_tick);
    const double timeout_s = wake == DDS_NEVER ? 1.0 : static_cast<double>(wake - now) * 1e-9;
    if (!WaitOnce(std::min(timeout_s, 1.0))) return false;
  }
}

}  // namespace derivlab::dds

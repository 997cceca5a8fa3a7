#include "derivlab/plant/pacer.h"

#include <cerrno>
#include <cmath>

namespace derivlab::plant {

namespace {
std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}
}  // namespace

RealtimePacer::RealtimePacer(double ts_s, double resync_s, const std::atomic<bool>& stop)
    : ts_ns_(std::llround(ts_s * 1e9)), resync_ns_(std::llround(resync_s * 1e9)), stop_(stop) {}

bool RealtimePacer::WaitForStep(std::uint64_t k) {
  if (stop_) return false;
  const std::int64_t now = MonotonicNs();
  if (!started_) {
    started_ = true;
    anchor_ns_ = now;
    anchor_k_ = k;
    return true;
  }
  const std::int64_t due = anchor_ns_ + static_cast<std::int64_t>(k - anchor_k_) * ts_ns_;
  if (now - due > resync_ns_) {
    ++overruns_;
    anchor_ns_ = now;
    anchor_k_ = k;
    return !stop_;
  }
  timespec t{static_cast<time_t>(due / 1000000000), static_cast<long>(due % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    if (stop_) return false;
  }
  return !stop_;
}

LogTimePacer::LogTimePacer(double rate, double resync_s, const std::atomic<bool>& stop)
    : rate_(rate), resync_ns_(std::llround(resync_s * 1e9)), stop_(stop) {}

bool LogTimePacer::WaitForSample(std::uint64_t /*k*/, double t_s) {
  if (stop_) return false;
  const std::int64_t now = MonotonicNs();
  if (!started_) {
    started_ = true;
    anchor_ns_ = now;
    anchor_t_s_ = t_s;
    return true;
  }
  const std::int64_t due = anchor_ns_ + std::llround((t_s - anchor_t_s_) / rate_ * 1e9);
  if (now - due > resync_ns_) {
    ++overruns_;
    anchor_ns_ = now;
    anchor_t_s_ = t_s;
    return !stop_;
  }
  timespec t{static_cast<time_t>(due / 1000000000), static_cast<long>(due % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    if (stop_) return false;
  }
  return !stop_;
}

}  // namespace derivlab::plant

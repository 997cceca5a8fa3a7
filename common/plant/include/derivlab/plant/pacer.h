#pragma once
/// @file
/// How the plant paces its steps, each policy its own class (no DDS here). LOCKSTEP is not a
/// pacer: it waits on the ControlCommand reader, so it lives in PlantNode::RunLockstep.

#include <atomic>
#include <cstdint>
#include <ctime>

namespace derivlab::plant {

class Pacer {
 public:
  virtual ~Pacer() = default;
  /// Blocks until step `k` (sample time k*Ts) is due; false when a stop was requested.
  virtual bool WaitForStep(std::uint64_t k) = 0;
  /// Blocks until sample `k` at time `t_s` is due; the default waits for step k.
  virtual bool WaitForSample(std::uint64_t k, double /*t_s*/) { return WaitForStep(k); }
  /// Steps that started late by more than the resync threshold (real time only).
  virtual std::uint64_t overruns() const { return 0; }
};

/// Real time: step k is due at start + k*Ts on CLOCK_MONOTONIC (clock_nanosleep, absolute).
/// After a stall longer than `resync_s` (e.g. SIGSTOP/SIGCONT) the schedule is re-anchored at
/// now instead of bursting to catch up; such steps are counted as overruns.
class RealtimePacer final : public Pacer {
 public:
  RealtimePacer(double ts_s, double resync_s, const std::atomic<bool>& stop);
  bool WaitForStep(std::uint64_t k) override;
  std::uint64_t overruns() const override { return overruns_; }

 private:
  std::int64_t ts_ns_;
  std::int64_t resync_ns_;
  const std::atomic<bool>& stop_;
  std::int64_t anchor_ns_ = 0;      // when step anchor_k_ is due
  std::uint64_t anchor_k_ = 0;
  bool started_ = false;
  std::uint64_t overruns_ = 0;
};

/// A recorded log's own time: the sample at t_s is due at start + (t_s - t_first) / rate on
/// CLOCK_MONOTONIC (rate 1 = real time, N = N times faster), so non-uniform spacing is kept.
/// Re-anchors after a stall longer than `resync_s` of wall time, as RealtimePacer.
class LogTimePacer final : public Pacer {
 public:
  LogTimePacer(double rate, double resync_s, const std::atomic<bool>& stop);
  bool WaitForStep(std::uint64_t) override { return !stop_.load(); }
  bool WaitForSample(std::uint64_t k, double t_s) override;
  std::uint64_t overruns() const override { return overruns_; }

 private:
  double rate_;
  std::int64_t resync_ns_;
  const std::atomic<bool>& stop_;
  std::int64_t anchor_ns_ = 0;  // when the sample at anchor_t_s_ was due
  double anchor_t_s_ = 0.0;
  bool started_ = false;
  std::uint64_t overruns_ = 0;
};

/// As fast as possible: never waits; the writers' flow control is the brake.
class FreeRunPacer final : public Pacer {
 public:
  explicit FreeRunPacer(const std::atomic<bool>& stop) : stop_(stop) {}
  bool WaitForStep(std::uint64_t) override { return !stop_.load(); }

 private:
  const std::atomic<bool>& stop_;
};

}  // namespace derivlab::plant

#pragma once
// Helpers for the lab's multi-process tests: real service processes on loopback DDS (the
// CYCLONEDDS_URI ctest sets), an in-process collector of their estimates and health.

#include <sys/types.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"

namespace derivlab::labtest {

/// A scratch folder for one test's configs and logs (kept under the build tree).
std::filesystem::path ScratchDir(const std::string& test);
/// Writes `text` to dir/name and returns the path.
std::filesystem::path WriteFile(const std::filesystem::path& dir, const std::string& name,
                                const std::string& text);
/// build/bin/<name>.
std::string Bin(const std::string& name);
/// Sets DERIVLAB_DOMAIN for this process and every child started after.
void UseDomain(int domain);

/// One child process; stdout+stderr go to `log`. The destructor kills it if still running.
class Process {
 public:
  Process(std::vector<std::string> argv, std::filesystem::path log);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  pid_t pid() const { return pid_; }
  void Signal(int sig) const;
  /// Waits up to timeout_s for the exit; returns the wait status, or nullopt on timeout.
  std::optional<int> Wait(double timeout_s);
  /// Exit code when it exited normally, -1 otherwise (call after Wait).
  int exit_code() const;
  bool running();
  std::string Log() const;

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::filesystem::path log_;
};

/// Runs argv to completion (up to timeout_s), returns {exit code, combined output}.
std::pair<int, std::string> RunToEnd(std::vector<std::string> argv, double timeout_s,
                                     const std::filesystem::path& log);

/// One received estimate, as the test needs it.
struct Est {
  std::uint64_t seq, source_seq;
  double sample_t_s, value, predicted_delay_s, predicted_std, window_s;
  int order, deriv, status, reject;
  std::uint32_t revision;
  double eval_t_s;  ///< the time the estimate is of (a rejected one: its sample time)
};

/// Subscribes (in a thread) to estimates, ground truth and health on the current domain.
class Collector {
 public:
  Collector();
  ~Collector();
  /// Copies of what arrived so far.
  std::vector<Est> Estimates(const std::string& variant) const;
  std::map<std::uint64_t, double> Truth(int channel, int deriv) const;  // seq -> value
  std::optional<derivlab_msg_ServiceHealth> Health(const std::string& service) const;
  /// Waits until pred() holds (checked every 20 ms) or timeout; returns pred().
  template <class P>
  bool WaitFor(P&& pred, double timeout_s) const {
    const auto end = dds_time() + dds::ToDuration(timeout_s);
    while (!pred()) {
      if (dds_time() > end) return pred();
      dds_sleepfor(DDS_MSECS(20));
    }
    return true;
  }
  std::size_t Count(const std::string& variant) const;
  /// Waits until `n` estimate writers (estimator processes) matched this reader, so that no
  /// estimate is written before the test listens.
  bool WaitForEstimators(std::uint32_t n, double timeout_s) const {
    return estimates_.WaitForWriters(n, timeout_s);
  }
  const dds::StatusCounters& estimate_status() const { return estimates_.counters(); }
  /// Estimate instances disposed or without writers, by variant id.
  bool Gone(const std::string& variant) const;
  dds::Participant& participant() { return participant_; }

 private:
  void Loop();
  dds::Participant participant_;
  dds::GuardCondition stop_;
  dds::Reader<derivlab_msg_Estimate> estimates_;
  dds::Reader<derivlab_msg_GroundTruth> truth_;
  dds::Reader<derivlab_msg_ServiceHealth> health_;
  mutable std::mutex mu_;
  std::map<std::string, std::vector<Est>> est_;
  std::map<std::string, bool> gone_;
  std::map<std::uint64_t, derivlab_msg_GroundTruth> truth_by_seq_;
  std::map<std::string, derivlab_msg_ServiceHealth> health_by_service_;
  std::thread thread_;
};

/// Checks that seq runs first, first+1, ... without gaps or repeats; returns "" or a message.
std::string CheckContiguous(const std::vector<std::uint64_t>& seqs);

/// The shift (in samples, 0..max_shift) that minimises the RMS difference between estimate
/// values and truth[source_seq - shift] over the given estimates (ready ones only).
int BestShift(const std::vector<Est>& est, const std::map<std::uint64_t, double>& truth,
              int max_shift);

}  // namespace derivlab::labtest

#pragma once
// The child processes of one distributed scenario run, by name.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "derivlab/lab/scenario.h"
#include "derivlab/process/child.h"

namespace derivlab::lab {

/// The recorder's process name (DistributedSpec::record).
inline constexpr const char* kRecorderName = "recorder";

class ScenarioServices {
 public:
  /// Children get DERIVLAB_DOMAIN = spec.domain and the caller's CYCLONEDDS_URI; configs and
  /// logs are in spec.dir, executables in spec.bin_dir.
  explicit ScenarioServices(const DistributedSpec& spec);

  /// Starts <bin_dir>/`exe` --config <dir>/`config` as `name` (log <dir>/<name>.log). Throws
  /// std::runtime_error when it cannot be started.
  void Start(const std::string& name, const std::string& exe, const std::string& config);
  /// Starts `ps` (env: the domain, and in a recorded run DERIVLAB_RECORDED_LAB) with its log
  /// <dir>/<name>.log.
  void Start(process::ProcessSpec ps);
  /// The process called `name`, or nullptr.
  process::ChildProcess* Find(const std::string& name) const;
  std::size_t size() const noexcept { return children_.size(); }

  /// The first process that ended unexpectedly (during start-up: any that ended at all).
  /// Expected ends: the controller's and the plant's ends of the experiment
  /// (service::IsExperimentEnd: hold/safe stop, rail hit, a peer's end, loss or silence), the
  /// primary estimator after KilledPrimary().
  process::ChildProcess* FirstFailure(bool startup = false);
  /// Sends SIGKILL to "est" and remembers that it was on purpose.
  void KillPrimary();
  bool killed_primary() const noexcept { return killed_primary_; }

  /// Waits for the controller and the diagnosis to end by themselves (briefly after
  /// `failed_early`), then stops every process still running (the monitor gets 20 s to write
  /// its report).
  void Finish(bool failed_early);
  /// How each process ended, in start order (the primary killed on purpose is no failure).
  std::vector<ServiceOutcome> Outcomes() const;

 private:
  const DistributedSpec& spec_;
  std::string dds_uri_;
  std::vector<std::unique_ptr<process::ChildProcess>> children_;
  bool killed_primary_ = false;
};

}  // namespace derivlab::lab

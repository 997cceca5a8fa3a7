#pragma once
/// @file
/// The lab launcher behind `derivlab lab up FILE.textproto`: starts the processes a deployment
/// file (idl/config/launch.proto) lists, prefixes every line they print with their name, stops
/// them all on SIGINT/SIGTERM or when the duration ends (SIGTERM, then SIGKILL after a grace
/// period), and reports which ones failed. Each process is a process::ChildProcess with its
/// output on pipes, in a process group of its own.
///
/// Every child gets CYCLONEDDS_URI (the repo's loopback profile unless the caller's
/// environment has one), DERIVLAB_DOMAIN as the caller has it, DERIVLAB_OUT when an output
/// folder is given, and with instances > 1 DERIVLAB_INSTANCE and DERIVLAB_SERVICE_NAME.

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "derivlab/process/spec.h"

namespace derivlab::lab {

/// A loaded deployment.
struct LabPlan {
  std::string description;
  std::vector<process::ProcessSpec> processes;  ///< one per instance, in start order
  double duration_s = 0.0;  ///< 0 = until interrupted or every process exited
  double grace_s = 10.0;
};

/// Loads and validates a deployment file. Bare executable names are looked up in `bin_dir`,
/// then in PATH; relative paths (executables, configs) are relative to the file's folder.
/// Throws config::ConfigError naming the file, field and value.
LabPlan LoadDeployment(const std::filesystem::path& file, const std::filesystem::path& bin_dir);

/// How to run a plan.
struct LaunchOptions {
  std::optional<double> duration_s;  ///< overrides the plan's duration
  std::string out_dir;               ///< "" = do not set DERIVLAB_OUT
  std::string default_dds_uri;       ///< CYCLONEDDS_URI when the environment has none
  std::ostream* out = nullptr;       ///< children's stdout lines and the launcher's own lines
  std::ostream* err = nullptr;       ///< children's stderr lines
  /// A process that runs beside the plan (the recorder of `lab up --record`): started before
  /// the plan's first process, so that it sees everything they publish, and stopped (SIGTERM)
  /// only once every process of the plan has ended. Its failure is reported (and fails the
  /// result) but does not stop the lab.
  std::optional<process::ProcessSpec> companion;
  /// NAME=value added to the environment of every process of the plan (not the companion's).
  std::vector<std::string> plan_env;
};

/// The recorder of `lab up --record FILE`: derivlab-recorder (from `bin_dir`, else PATH)
/// recording every derivlab/* topic into `mcap_file`, with its config (RecorderConfig) written
/// beside it as <stem>.recorder.textproto. Throws config::ConfigError when derivlab-recorder is
/// not found, std::runtime_error when the folder or the config cannot be written.
process::ProcessSpec RecorderProcess(const std::filesystem::path& mcap_file,
                                     const std::filesystem::path& bin_dir);

/// `lab up --metrics BASEPORT`: gives the i-th of `processes` DERIVLAB_METRICS_PORT=base+i and
/// DERIVLAB_METRICS_BIND=`bind`, which every derivlab service prefers to its config's `metrics`
/// field (common/service/metrics.h). Returns each process's name and port, in order. Throws
/// config::ConfigError when `base` is 0 or the last port would pass 65535.
std::vector<std::pair<std::string, std::uint16_t>> AssignMetricsPorts(
    const std::vector<process::ProcessSpec*>& processes, std::uint32_t base, const std::string& bind);
/// The LaunchOptions::plan_env entry of a recorded lab (service::kRecordedLabEnv=1): the
/// streams' writers wait for the recorder's readers before their first sample, so that the
/// recording holds every sample any reader got.
std::string RecordedLabEnv();

/// The outcome of a run.
struct LabResult {
  std::vector<process::ProcessResult> processes;
  bool interrupted = false;  ///< SIGINT/SIGTERM stopped it
  bool ok() const;
};

/// Runs the plan to its end (blocking). SIGINT/SIGTERM are handled for the duration of the call.
/// Throws std::runtime_error when a process cannot be started (the others are killed first).
LabResult RunLab(const LabPlan& plan, const LaunchOptions& options);

}  // namespace derivlab::lab

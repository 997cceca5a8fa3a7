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

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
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
};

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

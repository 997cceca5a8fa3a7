#pragma once
/// @file
/// The lab launcher behind `derivlab lab up FILE.textproto`: starts the processes a deployment
/// file (idl/config/launch.proto) lists, prefixes every line they print with their name, stops
/// them all on SIGINT/SIGTERM or when the duration ends (SIGTERM, then SIGKILL after a grace
/// period), and reports which ones failed.
///
/// Every child gets CYCLONEDDS_URI (the repo's loopback profile unless the caller's
/// environment has one), DERIVLAB_DOMAIN as the caller has it, DERIVLAB_OUT when an output
/// folder is given, and with instances > 1 DERIVLAB_INSTANCE and DERIVLAB_SERVICE_NAME.

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace derivlab::launch {

/// One process to start (one instance).
struct ProcessSpec {
  std::string name;                 ///< log prefix
  std::string executable;           ///< absolute path
  std::vector<std::string> args;    ///< arguments after argv[0]
  std::vector<std::string> env;     ///< extra "NAME=value" entries
  double start_delay_s = 0.0;       ///< wait after the previous start
};

/// A loaded deployment.
struct LabPlan {
  std::string description;
  std::vector<ProcessSpec> processes;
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

/// How one process ended.
struct ProcessResult {
  std::string name;
  int pid = 0;
  int exit_code = -1;        ///< exit status, or -1 when killed by a signal
  int term_signal = 0;       ///< the signal that killed it, 0 when it exited
  bool killed_after_grace = false;  ///< did not stop within the grace period after SIGTERM
  bool status_lost = false;  ///< it ended, but its exit status was reaped elsewhere (a failure)
  bool failed = false;       ///< non-zero exit, killed by an unexpected signal, or by SIGKILL
  std::string Describe() const;
};

/// The outcome of a run.
struct LabResult {
  std::vector<ProcessResult> processes;
  bool interrupted = false;  ///< SIGINT/SIGTERM stopped it
  bool ok() const;
};

/// Runs the plan to its end (blocking). SIGINT/SIGTERM are handled for the duration of the call.
/// Throws std::runtime_error when a process cannot be started (the others are stopped first).
LabResult RunLab(const LabPlan& plan, const LaunchOptions& options);

/// The folder of the running executable (/proc/self/exe), e.g. build/bin.
std::filesystem::path SelfDir();

}  // namespace derivlab::launch

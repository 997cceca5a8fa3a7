#pragma once
/// @file
/// One child process whose stdout and stderr go to a log file: started, watched and stopped
/// by its own pid only (never by name or process group). Used by `derivlab scenario` and the
/// multi-process tests; `derivlab lab up` (launcher.h) starts its processes with the same
/// environment rules.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/launch/launcher.h"

namespace derivlab::launch {

/// The environment of a child: the caller's, CYCLONEDDS_URI = `default_dds_uri` when the
/// caller has none (and `default_dds_uri` is not empty), DERIVLAB_OUT = `out_dir` when not
/// empty, then `extra` ("NAME=value", overriding). Sorted "NAME=value" strings.
std::vector<std::string> ChildEnvironment(const std::vector<std::string>& extra,
                                          const std::string& default_dds_uri,
                                          const std::string& out_dir = "");

/// What execve() needs to start `spec`, built before fork (the child must not allocate):
/// argv = executable + args, envp = `env` ("NAME=value"), both null-terminated.
class ExecArgs {
 public:
  ExecArgs(const ProcessSpec& spec, std::vector<std::string> env);
  ExecArgs(const ExecArgs&) = delete;
  ExecArgs& operator=(const ExecArgs&) = delete;
  const char* path() const noexcept { return exe_.c_str(); }
  char* const* argv() noexcept { return argv_.data(); }
  char* const* envp() noexcept { return envp_.data(); }

 private:
  std::string exe_;
  std::vector<std::string> args_, env_;
  std::vector<char*> argv_, envp_;
};

/// The loopback Cyclone DDS profile of this checkout: deploy/cyclonedds/loopback.xml in a
/// folder above `from` (build/bin -> repo) as a file:// URI; "" when there is none.
std::string FindLoopbackDdsUri(const std::filesystem::path& from);

/// A started process. Not copyable; the destructor stops it (SIGTERM, then SIGKILL after
/// 5 s) if it still runs.
class ChildProcess {
 public:
  /// Starts `spec.executable` with `spec.args` and `spec.env` (ChildEnvironment rules) and
  /// stdout + stderr appended to `log` (truncated first). Throws std::runtime_error naming the
  /// executable when it cannot be started (the log file cannot be opened, fork fails); an
  /// exec failure shows as exit code 127 with a line in the log.
  ChildProcess(const ProcessSpec& spec, const std::filesystem::path& log,
               const std::string& default_dds_uri = "");
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();

  const std::string& name() const noexcept { return spec_.name; }
  int pid() const noexcept { return pid_; }
  const std::filesystem::path& log() const noexcept { return log_; }
  /// Reaps the process if it ended; true while it runs.
  bool Running();
  /// How it ended; empty while it runs.
  const std::optional<ProcessResult>& result() const noexcept { return result_; }
  /// Waits up to `timeout_s` for it to end by itself; if it does not, stops it (Stop(grace_s))
  /// and the result says it was stopped. Returns the result.
  ProcessResult Wait(double timeout_s, double grace_s = 5.0);
  /// SIGTERM, then SIGKILL after `grace_s`; returns the result (a process that dies of our
  /// SIGTERM is not a failure, one that needs SIGKILL is).
  ProcessResult Stop(double grace_s = 5.0);
  /// Sends `sig` to the process (e.g. SIGKILL in a test of a crashed service).
  void Signal(int sig);
  /// The last `n` lines of the log.
  std::vector<std::string> TailLog(std::size_t n) const;

 private:
  void Reaped(int status);
  void Lost();  // it ended, but another waitpid took its status
  ProcessSpec spec_;
  std::filesystem::path log_;
  int pid_ = -1;
  bool term_sent_ = false;
  bool killed_ = false;
  std::optional<ProcessResult> result_;
};

}  // namespace derivlab::launch

#pragma once
/// @file
/// One child process, started, watched and stopped by its own pid only (never by name or
/// process group). Its stdout and stderr go to a log file, or to two pipes its owner reads.
/// `derivlab scenario`, `derivlab lab up` (lab::RunLab) and the multi-process tests start
/// their processes with it.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/process/spec.h"

namespace derivlab::process {

/// How a child is started, besides its ProcessSpec.
struct ChildOptions {
  /// stdout + stderr are appended to this file (truncated first); empty: they go to two pipes,
  /// read through stdout_fd() and stderr_fd().
  std::filesystem::path log;
  std::string default_dds_uri;     ///< CYCLONEDDS_URI when the caller has none (ChildEnvironment)
  std::string out_dir;             ///< DERIVLAB_OUT when not empty (ChildEnvironment)
  /// The child leads a process group of its own, so a Ctrl-C on the terminal reaches only the
  /// caller, which decides when the child stops. Default: the caller's group (Ctrl-C reaches both).
  bool own_process_group = false;
};

/// A started process. Not copyable; the destructor stops it (Stop(5.0)) if it still runs.
class ChildProcess {
 public:
  /// Starts `spec.executable` with `spec.args` and `spec.env` (ChildEnvironment rules with
  /// `default_dds_uri`) and stdout + stderr appended to `log` (truncated first). Throws
  /// std::runtime_error naming the executable when it cannot be started (the log file cannot be
  /// opened, fork fails); an exec failure shows as exit code 127 with a line in the log.
  ChildProcess(const ProcessSpec& spec, const std::filesystem::path& log,
               const std::string& default_dds_uri = "");
  /// The same with every option (output to pipes, DERIVLAB_OUT, own process group).
  ChildProcess(const ProcessSpec& spec, const ChildOptions& options);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();

  const std::string& name() const noexcept { return spec_.name; }
  int pid() const noexcept { return pid_; }
  /// The log file; empty when the output goes to pipes.
  const std::filesystem::path& log() const noexcept { return log_; }
  /// Reaps the process if it ended (waitpid by its pid, retried on EINTR); true while it runs.
  bool Running();
  /// How it ended; empty while it runs.
  const std::optional<ProcessResult>& result() const noexcept { return result_; }
  /// Blocks up to `timeout_s` for it to end by itself (a poll on its pidfd, no sleeps where the
  /// kernel gives one); true when it ended.
  bool WaitFor(double timeout_s);
  /// Waits up to `timeout_s` for it to end by itself; if it does not, stops it (Stop(grace_s))
  /// and the result says it was stopped. Returns the result.
  ProcessResult Wait(double timeout_s, double grace_s = 5.0);
  /// SIGTERM, then SIGKILL after `grace_s`; returns the result (a process that dies of our
  /// SIGTERM is not a failure, one that needs SIGKILL is).
  ProcessResult Stop(double grace_s = 5.0);
  /// Sends SIGTERM as the start of a stop and returns at once: dying of it is not a failure.
  void Terminate();
  /// Sends SIGKILL because the grace period after Terminate() is over and returns at once: the
  /// result says killed_after_grace, a failure.
  void Kill();
  /// Sends `sig` to the process (e.g. SIGKILL in a test of a crashed service); not counted as
  /// a stop, so dying of it is a failure.
  void Signal(int sig);
  /// The last `n` lines of the log (none when the output goes to pipes).
  std::vector<std::string> TailLog(std::size_t n) const;

  /// Readable (POLLIN) once the process ended: include it in a poll() loop, then call
  /// Running(). -1 when the kernel gives no pidfd: call Running() from time to time instead.
  int wait_fd() const noexcept { return pidfd_; }
  /// Non-blocking read ends of the stdout and stderr pipes (EOF when every writer is gone);
  /// -1 with a log file. Owned by this object.
  int stdout_fd() const noexcept { return out_fd_; }
  int stderr_fd() const noexcept { return err_fd_; }

 private:
  void Reaped(int status);
  void Lost();  // it ended, but another waitpid took its status
  ProcessSpec spec_;
  std::filesystem::path log_;
  int pid_ = -1;
  int pidfd_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  bool term_sent_ = false;
  bool killed_ = false;
  std::optional<ProcessResult> result_;
};

}  // namespace derivlab::process

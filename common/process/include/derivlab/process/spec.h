#pragma once
/// @file
/// What a child process is (ProcessSpec), how it ended (ProcessResult), and the argv/envp
/// execve() needs for it (ExecArgs).

#include <string>
#include <vector>

namespace derivlab::process {

/// One process to start (one instance).
struct ProcessSpec {
  std::string name;                 ///< its name in logs and results
  std::string executable;           ///< absolute path
  std::vector<std::string> args;    ///< arguments after argv[0]
  std::vector<std::string> env;     ///< extra "NAME=value" entries (override the inherited ones)
  double start_delay_s = 0.0;       ///< seconds a launcher waits after the previous start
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
  /// One line: "name (pid N): exited with code 3", "... killed by signal 9 (Killed)", ...
  std::string Describe() const;
};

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

}  // namespace derivlab::process

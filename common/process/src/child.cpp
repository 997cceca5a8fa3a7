#include "derivlab/process/child.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "derivlab/process/environment.h"

namespace derivlab::process {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// waitpid, retried when a signal interrupted it.
pid_t WaitPid(pid_t pid, int* status, int flags) {
  pid_t r;
  do {
    r = waitpid(pid, status, flags);
  } while (r == -1 && errno == EINTR);
  return r;
}

// A pidfd for `pid` (readable once it ended), or -1 when the kernel or a sandbox refuses one.
int PidFd(pid_t pid) {
#ifdef SYS_pidfd_open
  const long fd = syscall(SYS_pidfd_open, pid, 0);
  return fd < 0 ? -1 : static_cast<int>(fd);
#else
  (void)pid;
  return -1;
#endif
}

void CloseFd(int& fd) {
  if (fd >= 0) close(fd);
  fd = -1;
}

[[noreturn]] void CannotStart(const ProcessSpec& spec, const std::string& why) {
  throw std::runtime_error("cannot start " + spec.name + " (" + spec.executable + "): " + why);
}

}  // namespace

ChildProcess::ChildProcess(const ProcessSpec& spec, const fs::path& log, const std::string& default_dds_uri)
    : ChildProcess(spec, ChildOptions{log, default_dds_uri, "", false}) {}

ChildProcess::ChildProcess(const ProcessSpec& spec, const ChildOptions& options)
    : spec_(spec), log_(options.log) {
  // The child's stdout and stderr: the log file for both, or one pipe each.
  int child_out = -1, child_err = -1;
  if (!log_.empty()) {
    child_out = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (child_out < 0) {
      throw std::runtime_error("cannot start " + spec.name + ": log file " + log_.string() + ": " + strerror(errno));
    }
    child_err = child_out;
  } else {
    int out[2], err[2];
    if (pipe2(out, O_CLOEXEC) != 0) CannotStart(spec, std::string("pipe: ") + strerror(errno));
    if (pipe2(err, O_CLOEXEC) != 0) {
      const int e = errno;
      close(out[0]);
      close(out[1]);
      CannotStart(spec, std::string("pipe: ") + strerror(e));
    }
    out_fd_ = out[0];
    err_fd_ = err[0];
    child_out = out[1];
    child_err = err[1];
    fcntl(out_fd_, F_SETFL, O_NONBLOCK);
    fcntl(err_fd_, F_SETFL, O_NONBLOCK);
  }
  auto close_child_ends = [&] {
    close(child_out);
    if (child_err != child_out) close(child_err);
  };
  ExecArgs exec(spec, ChildEnvironment(spec.env, options.default_dds_uri, options.out_dir));
  const bool own_group = options.own_process_group;
  const pid_t pid = fork();
  if (pid < 0) {
    const int e = errno;
    close_child_ends();
    CloseFd(out_fd_);
    CloseFd(err_fd_);
    CannotStart(spec, std::string("fork: ") + strerror(e));
  }
  if (pid == 0) {
    // Only async-signal-safe calls from here to execve.
    if (own_group) setpgid(0, 0);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    dup2(child_out, STDOUT_FILENO);
    dup2(child_err, STDERR_FILENO);
    execve(exec.path(), exec.argv(), exec.envp());
    const char* msg = "exec failed: ";
    (void)!write(STDERR_FILENO, msg, strlen(msg));
    const char* why = strerror(errno);
    (void)!write(STDERR_FILENO, why, strlen(why));
    (void)!write(STDERR_FILENO, "\n", 1);
    _exit(127);
  }
  close_child_ends();
  pid_ = pid;
  pidfd_ = PidFd(pid);
}

ChildProcess::~ChildProcess() {
  if (!result_ && pid_ > 0) Stop(5.0);
  CloseFd(pidfd_);
  CloseFd(out_fd_);
  CloseFd(err_fd_);
}

void ChildProcess::Reaped(int status) {
  ProcessResult r;
  r.name = spec_.name;
  r.pid = pid_;
  r.killed_after_grace = killed_;
  if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
    r.failed = r.exit_code != 0 || killed_;
  } else if (WIFSIGNALED(status)) {
    r.term_signal = WTERMSIG(status);
    // Dying of the SIGTERM we sent is a (crude) clean stop; anything else is a failure.
    r.failed = !(term_sent_ && r.term_signal == SIGTERM) || killed_;
  }
  result_ = r;
}

void ChildProcess::Lost() {
  ProcessResult r;
  r.name = spec_.name;
  r.pid = pid_;
  r.killed_after_grace = killed_;
  r.status_lost = true;
  r.failed = true;  // nothing says it succeeded
  result_ = r;
}

bool ChildProcess::Running() {
  if (result_) return false;
  int status = 0;
  const pid_t r = WaitPid(pid_, &status, WNOHANG);
  if (r == pid_) {
    Reaped(status);
    return false;
  }
  if (r == -1) {  // ECHILD: reaped by someone else (SIGCHLD ignored, another waitpid)
    Lost();
    return false;
  }
  return true;
}

bool ChildProcess::WaitFor(double timeout_s) {
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(std::max(timeout_s, 0.0)));
  while (Running()) {
    const auto left = end - Clock::now();
    if (left <= Clock::duration::zero()) return false;
    if (pidfd_ >= 0) {
      const auto ms = std::chrono::ceil<std::chrono::milliseconds>(left).count();
      pollfd p{pidfd_, POLLIN, 0};
      const int n = poll(&p, 1, static_cast<int>(std::min<long long>(ms, 60'000)));
      // Readable means ended; Running() reaps it. Should the status not be there yet, do not spin.
      if (n > 0 && Running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    } else {
      // No pidfd from this kernel: nothing to block on but time.
      std::this_thread::sleep_for(std::min<Clock::duration>(left, std::chrono::milliseconds(10)));
    }
  }
  return true;
}

ProcessResult ChildProcess::Wait(double timeout_s, double grace_s) {
  if (WaitFor(timeout_s)) return *result_;
  return Stop(grace_s);
}

void ChildProcess::Terminate() {
  if (!Running()) return;
  kill(pid_, SIGTERM);
  term_sent_ = true;
}

void ChildProcess::Kill() {
  if (!Running()) return;
  killed_ = true;
  kill(pid_, SIGKILL);
}

ProcessResult ChildProcess::Stop(double grace_s) {
  if (!Running()) return *result_;
  Terminate();
  if (!WaitFor(grace_s)) {
    Kill();
    int status = 0;
    if (WaitPid(pid_, &status, 0) == pid_) {
      Reaped(status);
    } else {
      Lost();
    }
  }
  return *result_;
}

void ChildProcess::Signal(int sig) {
  if (Running()) kill(pid_, sig);
}

std::vector<std::string> ChildProcess::TailLog(std::size_t n) const {
  if (log_.empty()) return {};
  std::ifstream in(log_);
  std::deque<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    lines.push_back(line);
    if (lines.size() > n) lines.pop_front();
  }
  return {lines.begin(), lines.end()};
}

}  // namespace derivlab::process

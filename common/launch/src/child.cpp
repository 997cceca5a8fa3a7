#include "derivlab/launch/child.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <fstream>
#include <utility>
#include <map>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace derivlab::launch {

namespace fs = std::filesystem;

std::vector<std::string> ChildEnvironment(const std::vector<std::string>& extra,
                                          const std::string& default_dds_uri, const std::string& out_dir) {
  std::map<std::string, std::string> env;
  for (char** e = environ; *e; ++e) {
    std::string kv(*e);
    const auto eq = kv.find('=');
    if (eq != std::string::npos) env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  if (env["CYCLONEDDS_URI"].empty()) {
    if (!default_dds_uri.empty()) env["CYCLONEDDS_URI"] = default_dds_uri;
    else env.erase("CYCLONEDDS_URI");
  }
  if (!out_dir.empty()) env["DERIVLAB_OUT"] = out_dir;
  for (const auto& kv : extra) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  std::vector<std::string> out;
  out.reserve(env.size());
  for (const auto& [k, v] : env) out.push_back(k + "=" + v);
  return out;
}

ExecArgs::ExecArgs(const ProcessSpec& spec, std::vector<std::string> env)
    : exe_(spec.executable), args_(spec.args), env_(std::move(env)) {
  argv_.push_back(exe_.data());
  for (auto& a : args_) argv_.push_back(a.data());
  argv_.push_back(nullptr);
  for (auto& e : env_) envp_.push_back(e.data());
  envp_.push_back(nullptr);
}

std::string FindLoopbackDdsUri(const fs::path& from) {
  for (fs::path dir = from; !dir.empty(); dir = dir.parent_path()) {
    const fs::path p = dir / "deploy/cyclonedds/loopback.xml";
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return "file://" + p.string();
    if (dir == dir.root_path()) break;
  }
  return "";
}

ChildProcess::ChildProcess(const ProcessSpec& spec, const fs::path& log, const std::string& default_dds_uri)
    : spec_(spec), log_(log) {
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error("cannot start " + spec.name + ": log file " + log.string() + ": " + strerror(errno));
  }
  ExecArgs exec(spec, ChildEnvironment(spec.env, default_dds_uri));
  const pid_t pid = fork();
  if (pid < 0) {
    const int e = errno;
    close(fd);
    throw std::runtime_error("cannot start " + spec.name + " (" + spec.executable + "): fork: " + strerror(e));
  }
  if (pid == 0) {
    // Same process group as the caller: a Ctrl-C on the terminal reaches the children too.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    execve(exec.path(), exec.argv(), exec.envp());
    const char* msg = "exec failed: ";
    (void)!write(STDERR_FILENO, msg, strlen(msg));
    const char* why = strerror(errno);
    (void)!write(STDERR_FILENO, why, strlen(why));
    (void)!write(STDERR_FILENO, "\n", 1);
    _exit(127);
  }
  close(fd);
  pid_ = pid;
}

ChildProcess::~ChildProcess() {
  if (!result_ && pid_ > 0) Stop(5.0);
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
    r.failed = !(term_sent_ && r.term_signal == SIGTERM) || killed_;
  }
  result_ = r;
}

namespace {
// waitpid, retried when a signal interrupted it.
pid_t WaitPid(pid_t pid, int* status, int flags) {
  pid_t r;
  do {
    r = waitpid(pid, status, flags);
  } while (r == -1 && errno == EINTR);
  return r;
}
}  // namespace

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

ProcessResult ChildProcess::Wait(double timeout_s, double grace_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (Running()) {
    if (std::chrono::steady_clock::now() >= end) return Stop(grace_s);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return *result_;
}

ProcessResult ChildProcess::Stop(double grace_s) {
  if (!Running()) return *result_;
  kill(pid_, SIGTERM);
  term_sent_ = true;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
  while (Running()) {
    if (std::chrono::steady_clock::now() >= end) {
      killed_ = true;
      kill(pid_, SIGKILL);
      int status = 0;
      if (WaitPid(pid_, &status, 0) == pid_) {
        Reaped(status);
      } else {
        Lost();
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return *result_;
}

void ChildProcess::Signal(int sig) {
  if (Running()) kill(pid_, sig);
}

std::vector<std::string> ChildProcess::TailLog(std::size_t n) const {
  std::ifstream in(log_);
  std::deque<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    lines.push_back(line);
    if (lines.size() > n) lines.pop_front();
  }
  return {lines.begin(), lines.end()};
}

}  // namespace derivlab::launch

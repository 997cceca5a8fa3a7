#include "derivlab/launch/launcher.h"

#include "derivlab/launch/child.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <ostream>
#include <stdexcept>
#include <thread>

#include "derivlab/config/textproto.h"
#include "launch.pb.h"

extern char** environ;

namespace derivlab::launch {

namespace fs = std::filesystem;
using config::FieldError;

fs::path SelfDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

namespace {

bool IsExecutable(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0;
}

std::optional<fs::path> FindExecutable(const std::string& name, const fs::path& bin_dir,
                                       const fs::path& base) {
  if (name.find('/') != std::string::npos) {
    fs::path p(name);
    if (p.is_relative()) p = base / p;
    if (IsExecutable(p)) return fs::absolute(p).lexically_normal();
    return std::nullopt;
  }
  if (IsExecutable(bin_dir / name)) return bin_dir / name;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(start, end - start)) / name;
    if (end > start && IsExecutable(candidate)) return candidate;
    start = end + 1;
  }
  return std::nullopt;
}

}  // namespace

LabPlan LoadDeployment(const fs::path& file, const fs::path& bin_dir) {
  const auto d = config::LoadTextProto<config::Deployment>(file);
  const fs::path base = fs::absolute(file).parent_path();
  LabPlan plan;
  plan.description = d.description();
  plan.duration_s = d.duration_s();
  if (!(plan.duration_s >= 0) || !std::isfinite(plan.duration_s))
    FieldError(file, "duration_s", plan.duration_s, "is not a non-negative number of seconds");
  if (d.grace_s() != 0) plan.grace_s = d.grace_s();
  if (!(plan.grace_s > 0)) FieldError(file, "grace_s", plan.grace_s, "is not positive");
  if (d.process_size() == 0) config::MissingField(file, "process", "list at least one process");
  std::map<std::string, int> names;
  for (int i = 0; i < d.process_size(); ++i) {
    const auto& p = d.process(i);
    const std::string f = "process[" + std::to_string(i) + "]";
    if (p.name().empty()) config::MissingField(file, f + ".name");
    if (names.count(p.name())) FieldError(file, f + ".name", p.name(), "is used by an earlier process");
    names[p.name()] = i;
    if (p.executable().empty()) config::MissingField(file, f + ".executable");
    const auto exe = FindExecutable(p.executable(), bin_dir, base);
    if (!exe)
      FieldError(file, f + ".executable", p.executable(),
                 "is not an executable file (looked in " + bin_dir.string() + " and PATH)");
    std::vector<std::string> args;
    if (!p.config().empty()) {
      fs::path cfg(p.config());
      if (cfg.is_relative()) cfg = base / cfg;
      cfg = cfg.lexically_normal();
      std::error_code ec;
      if (!fs::is_regular_file(cfg, ec)) FieldError(file, f + ".config", p.config(), "is not a file (" + cfg.string() + ")");
      args = {"--config", cfg.string()};
    }
    args.insert(args.end(), p.args().begin(), p.args().end());
    for (const auto& e : p.env())
      if (e.find('=') == std::string::npos || e.front() == '=')
        FieldError(file, f + ".env", e, "is not NAME=value");
    if (!(p.start_delay_s() >= 0)) FieldError(file, f + ".start_delay_s", p.start_delay_s(), "is negative");
    const unsigned instances = p.instances() == 0 ? 1 : p.instances();
    for (unsigned k = 1; k <= instances; ++k) {
      ProcessSpec s;
      s.name = instances == 1 ? p.name() : p.name() + "-" + std::to_string(k);
      s.executable = exe->string();
      s.args = args;
      s.env.assign(p.env().begin(), p.env().end());
      if (instances > 1) {
        s.env.push_back("DERIVLAB_INSTANCE=" + std::to_string(k));
        s.env.push_back("DERIVLAB_SERVICE_NAME=" + s.name);
      }
      s.start_delay_s = k == 1 ? p.start_delay_s() : 0.0;
      plan.processes.push_back(std::move(s));
    }
  }
  return plan;
}

std::string ProcessResult::Describe() const {
  std::string s = name + " (pid " + std::to_string(pid) + "): ";
  if (killed_after_grace) return s + "did not stop within the grace period; killed";
  if (status_lost)
    return s + "ended, but its exit status is lost (reaped elsewhere: is SIGCHLD ignored?)";
  if (term_signal != 0) return s + "killed by signal " + std::to_string(term_signal) + " (" + strsignal(term_signal) + ")";
  return s + "exited with code " + std::to_string(exit_code);
}

bool LabResult::ok() const {
  return std::none_of(processes.begin(), processes.end(), [](const auto& p) { return p.failed; });
}

namespace {

using Clock = std::chrono::steady_clock;

struct Child {
  ProcessSpec spec;
  pid_t pid = -1;
  int out_fd = -1;
  int err_fd = -1;
  std::string out_buf, err_buf;
  bool running = false;
  bool term_sent = false;
  ProcessResult result;
};

/// Blocks SIGINT/SIGTERM/SIGCHLD for the call and reads them from a signalfd; restores the
/// mask at the end.
class SignalScope {
 public:
  SignalScope() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    sigaddset(&set_, SIGCHLD);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
    fd_ = signalfd(-1, &set_, SFD_CLOEXEC | SFD_NONBLOCK);
    if (fd_ < 0) throw std::runtime_error(std::string("signalfd: ") + strerror(errno));
  }
  ~SignalScope() {
    close(fd_);
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  int fd() const { return fd_; }
  const sigset_t& old_mask() const { return old_; }

 private:
  sigset_t set_{}, old_{};
  int fd_ = -1;
};

class Lab {
 public:
  Lab(const LabPlan& plan, const LaunchOptions& o) : plan_(plan), o_(o) {
    for (const auto& p : plan.processes) width_ = std::max(width_, p.name.size());
    width_ = std::max<std::size_t>(width_, 3);
  }

  LabResult Run() {
    const double duration = o_.duration_s ? *o_.duration_s : plan_.duration_s;
    Say(plan_.description.empty() ? "starting " + std::to_string(plan_.processes.size()) + " process(es)"
                                  : plan_.description);
    const auto t0 = Clock::now();
    for (const auto& spec : plan_.processes) {
      if (spec.start_delay_s > 0) Pump(Clock::now() + Seconds(spec.start_delay_s));
      if (stopping_) break;
      Start(spec);
    }
    const auto end = duration > 0 ? t0 + Seconds(duration) : Clock::time_point::max();
    while (AnyRunning()) {
      if (!stopping_ && Clock::now() >= end) {
        Say("duration of " + Format(duration) + " s over: stopping");
        StopAll();
      }
      if (stopping_ && Clock::now() >= kill_at_) KillRemaining();
      auto wake = stopping_ ? kill_at_ : end;
      Pump(std::min(wake, Clock::now() + std::chrono::milliseconds(500)));
    }
    DrainAll();
    LabResult r;
    r.interrupted = interrupted_;
    for (auto& c : children_) {
      r.processes.push_back(c.result);
      if (c.result.failed) Say("FAILED: " + c.result.Describe());
    }
    Say(r.ok() ? "all processes ended cleanly" : "some processes failed");
    return r;
  }

  ~Lab() {
    // Only reached with children running when something threw: do not leave them behind.
    for (auto& c : children_)
      if (c.running) kill(c.pid, SIGKILL);
    for (auto& c : children_)
      if (c.running) waitpid(c.pid, nullptr, 0);
  }

  SignalScope signals_;

 private:
  static Clock::duration Seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  static std::string Format(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
  }
  void Say(const std::string& line) { Emit(*o_.out, "lab", line); }
  void Emit(std::ostream& os, const std::string& name, const std::string& line) {
    std::string pad(width_ > name.size() ? width_ - name.size() : 0, ' ');
    os << name << pad << " | " << line << '\n';
    os.flush();
  }

  void Start(const ProcessSpec& spec) {
    int out[2], err[2];
    if (pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0)
      throw std::runtime_error(std::string("pipe: ") + strerror(errno));
    ExecArgs exec(spec, ChildEnvironment(spec.env, o_.default_dds_uri, o_.out_dir));

    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork: ") + strerror(errno));
    if (pid == 0) {
      // Child: its own process group (the launcher decides when it stops), default signals.
      setpgid(0, 0);
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      dup2(out[1], STDOUT_FILENO);
      dup2(err[1], STDERR_FILENO);
      execve(exec.path(), exec.argv(), exec.envp());
      const char* msg = "derivlab lab: exec failed\n";
      (void)!write(STDERR_FILENO, msg, strlen(msg));
      _exit(127);
    }
    close(out[1]);
    close(err[1]);
    fcntl(out[0], F_SETFL, O_NONBLOCK);
    fcntl(err[0], F_SETFL, O_NONBLOCK);
    Child c;
    c.spec = spec;
    c.pid = pid;
    c.out_fd = out[0];
    c.err_fd = err[0];
    c.running = true;
    c.result.name = spec.name;
    c.result.pid = pid;
    children_.push_back(std::move(c));
    std::string cmd = spec.executable;
    for (const auto& a : spec.args) cmd += " " + a;
    Say("started " + spec.name + " (pid " + std::to_string(pid) + "): " + cmd);
  }

  bool AnyRunning() const {
    return std::any_of(children_.begin(), children_.end(), [](const Child& c) { return c.running; });
  }

  void StopAll() {
    if (stopping_) return;
    stopping_ = true;
    kill_at_ = Clock::now() + Seconds(plan_.grace_s);
    for (auto& c : children_) {
      if (!c.running) continue;
      kill(c.pid, SIGTERM);
      c.term_sent = true;
    }
  }

  void KillRemaining() {
    for (auto& c : children_) {
      if (!c.running || c.result.killed_after_grace) continue;
      Say(c.spec.name + " still running " + Format(plan_.grace_s) + " s after SIGTERM: SIGKILL");
      kill(c.pid, SIGKILL);
      c.result.killed_after_grace = true;
    }
    kill_at_ = Clock::time_point::max();
  }

  void Reap() {
    for (;;) {
      int status = 0;
      const pid_t pid = waitpid(-1, &status, WNOHANG);
      if (pid <= 0) return;
      for (auto& c : children_) {
        if (c.pid != pid || !c.running) continue;
        c.running = false;
        DrainFd(c, c.out_fd, c.out_buf, true);
        DrainFd(c, c.err_fd, c.err_buf, false);
        auto& r = c.result;
        if (WIFEXITED(status)) {
          r.exit_code = WEXITSTATUS(status);
          r.failed = r.exit_code != 0 || r.killed_after_grace;
        } else if (WIFSIGNALED(status)) {
          r.term_signal = WTERMSIG(status);
          // Dying of the SIGTERM we sent is a (crude) clean stop; anything else is a failure.
          r.failed = !(c.term_sent && r.term_signal == SIGTERM) || r.killed_after_grace;
        }
        Say(r.Describe());
        if (r.failed && !stopping_) {
          Say(c.spec.name + " failed: stopping the lab");
          StopAll();
        }
      }
    }
  }

  // Reads what is available on fd; complete lines are emitted with the child's prefix.
  void DrainFd(Child& c, int& fd, std::string& buf, bool is_out) {
    if (fd < 0) return;
    char tmp[4096];
    for (;;) {
      const ssize_t n = read(fd, tmp, sizeof tmp);
      if (n > 0) {
        buf.append(tmp, static_cast<std::size_t>(n));
        std::size_t pos;
        while ((pos = buf.find('\n')) != std::string::npos) {
          Emit(is_out ? *o_.out : *o_.err, c.spec.name, buf.substr(0, pos));
          buf.erase(0, pos + 1);
        }
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
        // With the child gone nothing more can come, but grandchildren may hold the pipe:
        // keep the fd until EOF.
        return;
      }
      // EOF or error.
      if (!buf.empty()) Emit(is_out ? *o_.out : *o_.err, c.spec.name, buf);
      buf.clear();
      close(fd);
      fd = -1;
      return;
    }
  }

  void DrainAll() {
    // Children are gone; read what is left in the pipes (bounded wait for EOF).
    const auto until = Clock::now() + std::chrono::seconds(2);
    while (Clock::now() < until) {
      bool open = false;
      for (auto& c : children_) {
        DrainFd(c, c.out_fd, c.out_buf, true);
        DrainFd(c, c.err_fd, c.err_buf, false);
        open |= c.out_fd >= 0 || c.err_fd >= 0;
      }
      if (!open) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (auto& c : children_) {
      if (c.out_fd >= 0) close(c.out_fd);
      if (c.err_fd >= 0) close(c.err_fd);
      c.out_fd = c.err_fd = -1;
    }
  }

  // Waits for output, signals or `until`, and handles what came.
  void Pump(Clock::time_point until) {
    do {
      std::vector<pollfd> fds;
      fds.push_back({signals_.fd(), POLLIN, 0});
      std::vector<std::pair<Child*, bool>> owners;
      for (auto& c : children_) {
        if (c.out_fd >= 0) { fds.push_back({c.out_fd, POLLIN, 0}); owners.emplace_back(&c, true); }
        if (c.err_fd >= 0) { fds.push_back({c.err_fd, POLLIN, 0}); owners.emplace_back(&c, false); }
      }
      const auto now = Clock::now();
      int timeout_ms = 0;
      if (until > now)
        timeout_ms = static_cast<int>(std::min<long long>(
            std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count() + 1, 500));
      const int n = poll(fds.data(), fds.size(), timeout_ms);
      if (n < 0 && errno != EINTR) throw std::runtime_error(std::string("poll: ") + strerror(errno));
      if (n > 0) {
        if (fds[0].revents & POLLIN) HandleSignals();
        for (std::size_t i = 1; i < fds.size(); ++i) {
          if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
          auto [c, is_out] = owners[i - 1];
          if (is_out) DrainFd(*c, c->out_fd, c->out_buf, true);
          else DrainFd(*c, c->err_fd, c->err_buf, false);
        }
      }
      Reap();
    } while (Clock::now() < until);
  }

  void HandleSignals() {
    signalfd_siginfo si{};
    while (read(signals_.fd(), &si, sizeof si) == sizeof si) {
      if (si.ssi_signo == SIGCHLD) continue;  // reaped in Pump
      if (!stopping_) {
        Say(std::string(si.ssi_signo == SIGINT ? "SIGINT" : "SIGTERM") + ": stopping every process");
        interrupted_ = true;
        StopAll();
      } else {
        Say("second signal: killing every process now");
        KillRemaining();
      }
    }
  }

  const LabPlan& plan_;
  LaunchOptions o_;
  std::size_t width_ = 3;
  std::vector<Child> children_;
  bool stopping_ = false;
  bool interrupted_ = false;
  Clock::time_point kill_at_ = Clock::time_point::max();
};

}  // namespace

LabResult RunLab(const LabPlan& plan, const LaunchOptions& options) {
  LaunchOptions o = options;
  if (o.out == nullptr) throw std::invalid_argument("RunLab: no output stream");
  if (o.err == nullptr) o.err = o.out;
  if (!o.out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.out_dir, ec);
    if (ec) throw std::runtime_error("--out " + o.out_dir + ": cannot create: " + ec.message());
    o.out_dir = fs::absolute(o.out_dir).string();
  }
  Lab lab(plan, o);
  return lab.Run();
}

}  // namespace derivlab::launch

#include "derivlab/lab/launcher.h"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <ostream>
#include <stdexcept>

#include "derivlab/config/textproto.h"
#include "derivlab/process/child.h"
#include "derivlab/service/service.h"
#include "launch.pb.h"
#include "recorder.pb.h"

#include <google/protobuf/text_format.h>

#include "derivlab/text/number.h"

namespace derivlab::lab {

using text::Num;

namespace fs = std::filesystem;
using config::FieldError;
using process::ChildProcess;
using process::ProcessSpec;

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

std::vector<std::pair<std::string, std::uint16_t>> AssignMetricsPorts(
    const std::vector<ProcessSpec*>& processes, std::uint32_t base, const std::string& bind) {
  if (base == 0 || base + processes.size() - 1 > 65535)
    throw config::ConfigError("--metrics " + std::to_string(base) + ": the ports " +
                              std::to_string(base) + ".." +
                              std::to_string(base + processes.size() - 1) +
                              " of the lab's processes are not all in 1..65535");
  std::vector<std::pair<std::string, std::uint16_t>> ports;
  for (std::size_t i = 0; i < processes.size(); ++i) {
    const auto port = static_cast<std::uint16_t>(base + i);
    processes[i]->env.push_back("DERIVLAB_METRICS_PORT=" + std::to_string(port));
    processes[i]->env.push_back("DERIVLAB_METRICS_BIND=" + bind);
    ports.emplace_back(processes[i]->name, port);
  }
  return ports;
}

ProcessSpec RecorderProcess(const fs::path& mcap_file, const fs::path& bin_dir) {
  const auto exe = FindExecutable("derivlab-recorder", bin_dir, bin_dir);
  if (!exe)
    throw config::ConfigError("--record: derivlab-recorder is not an executable file (looked in " +
                              bin_dir.string() + " and PATH)");
  const fs::path out = fs::absolute(mcap_file).lexically_normal();
  std::error_code ec;
  fs::create_directories(out.parent_path(), ec);
  if (ec) throw std::runtime_error("--record " + mcap_file.string() + ": cannot create its folder: " + ec.message());
  config::RecorderConfig cfg;
  cfg.set_name("recorder");
  cfg.set_out(out.string());
  std::string text;
  google::protobuf::TextFormat::PrintToString(cfg, &text);
  const fs::path cfg_file = out.parent_path() / (out.stem().string() + ".recorder.textproto");
  std::ofstream f(cfg_file);
  f << "# derivlab-recorder of `derivlab lab up --record`\n" << text;
  f.close();
  if (!f) throw std::runtime_error(cfg_file.string() + ": cannot write the recorder's config");
  ProcessSpec s;
  s.name = "recorder";
  s.executable = exe->string();
  s.args = {"--config", cfg_file.string()};
  return s;
}

std::string RecordedLabEnv() { return std::string(service::kRecordedLabEnv) + "=1"; }

bool LabResult::ok() const {
  return std::none_of(processes.begin(), processes.end(), [](const auto& p) { return p.failed; });
}

namespace {

using Clock = std::chrono::steady_clock;

/// One started process and what the launcher still has to read from it.
struct Child {
  std::unique_ptr<ChildProcess> process;
  std::string out_buf, err_buf;
  bool out_open = true;   ///< no EOF on its stdout pipe yet
  bool err_open = true;   ///< no EOF on its stderr pipe yet
  bool killed = false;    ///< sent SIGKILL after the grace
  bool reported = false;  ///< its end was announced
  bool companion = false; ///< LaunchOptions::companion: stopped after the others
};

/// Blocks SIGINT/SIGTERM for the call and reads them from a signalfd; restores the mask at the
/// end.
class SignalScope {
 public:
  SignalScope() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
    fd_ = signalfd(-1, &set_, SFD_CLOEXEC | SFD_NONBLOCK);
    if (fd_ < 0) throw std::runtime_error(std::string("signalfd: ") + strerror(errno));
  }
  ~SignalScope() {
    close(fd_);
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  int fd() const { return fd_; }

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
    if (o_.companion) {
      Start(*o_.companion);
      children_.back().companion = true;
    }
    for (const auto& spec : plan_.processes) {
      if (spec.start_delay_s > 0) Pump(Clock::now() + Seconds(spec.start_delay_s));
      if (stopping_) break;
      ProcessSpec s = spec;
      s.env.insert(s.env.end(), o_.plan_env.begin(), o_.plan_env.end());
      Start(s);
    }
    const auto end = duration > 0 ? t0 + Seconds(duration) : Clock::time_point::max();
    while (AnyRunning()) {
      if (!stopping_ && Clock::now() >= end) {
        Say("duration of " + Format(duration) + " s over: stopping");
        StopAll();
      }
      if (stopping_ && Clock::now() >= kill_at_) KillRemaining();
      StopCompanionWhenAlone();
      auto wake = stopping_ ? kill_at_ : end;
      Pump(std::min(wake, Clock::now() + std::chrono::milliseconds(500)));
    }
    DrainAll();
    LabResult r;
    r.interrupted = interrupted_;
    for (auto& c : children_) {
      r.processes.push_back(*c.process->result());
      if (r.processes.back().failed) Say("FAILED: " + r.processes.back().Describe());
    }
    Say(r.ok() ? "all processes ended cleanly" : "some processes failed");
    return r;
  }

  ~Lab() {
    // Only reached with children running when something threw: do not leave them behind.
    for (auto& c : children_) c.process->Kill();
  }

 private:
  static Clock::duration Seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  static std::string Format(double v) { return Num(v, 6); }
  void Say(const std::string& line) { Emit(*o_.out, "lab", line); }
  void Emit(std::ostream& os, const std::string& name, const std::string& line) {
    std::string pad(width_ > name.size() ? width_ - name.size() : 0, ' ');
    os << name << pad << " | " << line << '\n';
    os.flush();
  }

  void Start(const ProcessSpec& spec) {
    process::ChildOptions co;
    co.default_dds_uri = o_.default_dds_uri;
    co.out_dir = o_.out_dir;
    co.own_process_group = true;  // the launcher decides when its processes stop
    Child c;
    c.process = std::make_unique<ChildProcess>(spec, co);
    const int pid = c.process->pid();
    children_.push_back(std::move(c));
    std::string cmd = spec.executable;
    for (const auto& a : spec.args) cmd += " " + a;
    Say("started " + spec.name + " (pid " + std::to_string(pid) + "): " + cmd);
  }

  // A process counts as running until Reap() announced its end.
  bool AnyRunning() const {
    return std::any_of(children_.begin(), children_.end(), [](const Child& c) { return !c.reported; });
  }

  void StopAll() {
    if (stopping_) return;
    stopping_ = true;
    kill_at_ = Clock::now() + Seconds(plan_.grace_s);
    for (auto& c : children_)
      if (!c.companion) c.process->Terminate();
  }

  // Once every process of the plan has ended, the companion is told to stop (it has seen all
  // they published), with the grace period of its own.
  void StopCompanionWhenAlone() {
    if (companion_stopped_) return;
    bool companion_running = false;
    for (const auto& c : children_) {
      if (!c.companion && !c.reported) return;
      if (c.companion && !c.reported) companion_running = true;
    }
    if (!companion_running) return;
    companion_stopped_ = true;
    stopping_ = true;
    kill_at_ = Clock::now() + Seconds(plan_.grace_s);
    for (auto& c : children_)
      if (c.companion) c.process->Terminate();
  }

  void KillRemaining() {
    for (auto& c : children_) {
      if (c.killed || !c.process->Running()) continue;
      Say(c.process->name() + " still running " + Format(plan_.grace_s) + " s after SIGTERM: SIGKILL");
      c.process->Kill();
      c.killed = true;
    }
    kill_at_ = Clock::time_point::max();
  }

  // Announces every process that ended since the last call.
  void Reap() {
    for (auto& c : children_) {
      if (c.reported || c.process->Running()) continue;
      c.reported = true;
      Drain(c, true);
      Drain(c, false);
      const auto& r = *c.process->result();
      Say(r.Describe());
      if (r.failed && c.companion) {
        Say(c.process->name() + " failed: the lab goes on without it");
      } else if (r.failed && !stopping_) {
        Say(c.process->name() + " failed: stopping the lab");
        StopAll();
      }
    }
  }

  // Reads what is available on one of c's pipes; complete lines are emitted with its prefix.
  void Drain(Child& c, bool is_out) {
    bool& open = is_out ? c.out_open : c.err_open;
    if (!open) return;
    const int fd = is_out ? c.process->stdout_fd() : c.process->stderr_fd();
    std::string& buf = is_out ? c.out_buf : c.err_buf;
    std::ostream& os = is_out ? *o_.out : *o_.err;
    char tmp[4096];
    for (;;) {
      const ssize_t n = read(fd, tmp, sizeof tmp);
      if (n > 0) {
        buf.append(tmp, static_cast<std::size_t>(n));
        std::size_t pos;
        while ((pos = buf.find('\n')) != std::string::npos) {
          Emit(os, c.process->name(), buf.substr(0, pos));
          buf.erase(0, pos + 1);
        }
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
        // With the child gone nothing more can come, but grandchildren may hold the pipe:
        // keep reading until EOF.
        return;
      }
      // EOF or error.
      if (!buf.empty()) Emit(os, c.process->name(), buf);
      buf.clear();
      open = false;
      return;
    }
  }

  void DrainAll() {
    // Children are gone; read what is left in the pipes (up to 2 s for EOF: grandchildren
    // may still hold them).
    const auto until = Clock::now() + std::chrono::seconds(2);
    for (;;) {
      std::vector<pollfd> fds;
      for (auto& c : children_) {
        Drain(c, true);
        Drain(c, false);
        if (c.out_open) fds.push_back({c.process->stdout_fd(), POLLIN, 0});
        if (c.err_open) fds.push_back({c.process->stderr_fd(), POLLIN, 0});
      }
      const auto now = Clock::now();
      if (fds.empty() || now >= until) break;
      const auto ms = std::chrono::ceil<std::chrono::milliseconds>(until - now).count();
      if (poll(fds.data(), fds.size(), static_cast<int>(ms)) < 0 && errno != EINTR)
        throw std::runtime_error(std::string("poll: ") + strerror(errno));
    }
  }

  // Waits for output, a process's end, signals or `until`, and handles what came.
  void Pump(Clock::time_point until) {
    do {
      std::vector<pollfd> fds;
      fds.push_back({signals_.fd(), POLLIN, 0});
      std::vector<std::pair<Child*, bool>> owners;  // per pipe fd (after the signalfd)
      bool blind = false;  // a running child without a pidfd: its end wakes nobody
      for (auto& c : children_) {
        if (c.out_open) { fds.push_back({c.process->stdout_fd(), POLLIN, 0}); owners.emplace_back(&c, true); }
        if (c.err_open) { fds.push_back({c.process->stderr_fd(), POLLIN, 0}); owners.emplace_back(&c, false); }
      }
      for (auto& c : children_) {
        if (c.reported) continue;
        if (c.process->wait_fd() >= 0) fds.push_back({c.process->wait_fd(), POLLIN, 0});
        else blind = true;
      }
      const auto now = Clock::now();
      int timeout_ms = 0;
      if (until > now)
        timeout_ms = static_cast<int>(std::min<long long>(
            std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count() + 1, blind ? 10 : 500));
      const int n = poll(fds.data(), fds.size(), timeout_ms);
      if (n < 0 && errno != EINTR) throw std::runtime_error(std::string("poll: ") + strerror(errno));
      if (n > 0) {
        if (fds[0].revents & POLLIN) HandleSignals();
        for (std::size_t i = 0; i < owners.size(); ++i) {
          if (!(fds[i + 1].revents & (POLLIN | POLLHUP | POLLERR))) continue;
          auto [c, is_out] = owners[i];
          Drain(*c, is_out);
        }
      }
      Reap();
    } while (Clock::now() < until);
  }

  void HandleSignals() {
    signalfd_siginfo si{};
    while (read(signals_.fd(), &si, sizeof si) == sizeof si) {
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

  SignalScope signals_;
  const LabPlan& plan_;
  LaunchOptions o_;
  std::size_t width_ = 3;
  std::vector<Child> children_;
  bool stopping_ = false;
  bool interrupted_ = false;
  bool companion_stopped_ = false;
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

}  // namespace derivlab::lab

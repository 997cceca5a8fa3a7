#include "lab_harness.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

extern char** environ;

namespace derivlab::labtest {

namespace fs = std::filesystem;

fs::path ScratchDir(const std::string& test) {
  const fs::path dir = fs::path(DERIVLAB_BIN_DIR).parent_path() / "test-scratch" / "lab" / test;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path WriteFile(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string Bin(const std::string& name) { return std::string(DERIVLAB_BIN_DIR) + "/" + name; }

void UseDomain(int domain) {
  setenv("DERIVLAB_DOMAIN", std::to_string(domain).c_str(), 1);
  // Hard rule: loopback only. ctest sets the profile; a hand-run test binary gets it here.
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0')
    setenv("CYCLONEDDS_URI", "file://" DERIVLAB_SOURCE_DIR "/deploy/cyclonedds/loopback.xml", 1);
}

Process::Process(std::vector<std::string> argv, fs::path log) : log_(std::move(log)) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const int rc = posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("posix_spawn " + argv[0] + ": " + strerror(rc));
}

Process::~Process() {
  if (!status_ && pid_ > 0) {
    kill(pid_, SIGKILL);
    int st = 0;
    waitpid(pid_, &st, 0);
  }
}

void Process::Signal(int sig) const { kill(pid_, sig); }

std::optional<int> Process::Wait(double timeout_s) {
  if (status_) return status_;
  const auto end = dds_time() + dds::ToDuration(timeout_s);
  for (;;) {
    int st = 0;
    const pid_t r = waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      status_ = st;
      return status_;
    }
    if (dds_time() > end) return std::nullopt;
    dds_sleepfor(DDS_MSECS(10));
  }
}

int Process::exit_code() const {
  return status_ && WIFEXITED(*status_) ? WEXITSTATUS(*status_) : -1;
}

bool Process::running() { return !Wait(0).has_value(); }

std::string Process::Log() const {
  std::ifstream in(log_);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::pair<int, std::string> RunToEnd(std::vector<std::string> argv, double timeout_s,
                                     const fs::path& log) {
  Process p(std::move(argv), log);
  if (!p.Wait(timeout_s)) {
    p.Signal(SIGKILL);
    p.Wait(5);
    return {-2, p.Log()};
  }
  return {p.exit_code(), p.Log()};
}

Collector::Collector()
    : stop_(participant_),
      estimates_(participant_, dds::EstimateQos(0.0, dds::Delivery::kLossless)),
      truth_(participant_, dds::SensorStreamQos(0.0, dds::Delivery::kLossless)),
      health_(participant_, dds::HealthQos(0.0)) {
  thread_ = std::thread([this] { Loop(); });
}

Collector::~Collector() {
  stop_.Trigger();
  thread_.join();
}

void Collector::Loop() {
  dds::WaitSet ws(participant_);
  ws.Attach(estimates_.condition(), [this] {
    estimates_.Take([this](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
      std::lock_guard lock(mu_);
      const std::string id(msg::GetName(e.variant_id));
      gone_[id] = info.instance_gone();
      if (!info.valid_data) return;
      est_[id].push_back(Est{e.seq, e.source_seq, e.sample_t_s, e.value, e.predicted_delay_s,
                             e.predicted_std, e.window_s, e.order, e.deriv, e.status,
                             e.reject_reason, e.config_revision, e.eval_t_s});
    });
  });
  ws.Attach(truth_.condition(), [this] {
    truth_.Take([this](const derivlab_msg_GroundTruth& g, const dds::SampleInfo& info) {
      if (!info.valid_data) return;
      std::lock_guard lock(mu_);
      truth_by_seq_[g.seq] = g;
    });
  });
  ws.Attach(health_.condition(), [this] {
    health_.Take([this](const derivlab_msg_ServiceHealth& h, const dds::SampleInfo& info) {
      if (!info.valid_data) return;
      std::lock_guard lock(mu_);
      health_by_service_[std::string(msg::GetName(h.service))] = h;
    });
  });
  ws.AttachStop(stop_);
  ws.Run();
}

std::vector<Est> Collector::Estimates(const std::string& variant) const {
  std::lock_guard lock(mu_);
  auto it = est_.find(variant);
  return it == est_.end() ? std::vector<Est>{} : it->second;
}

std::size_t Collector::Count(const std::string& variant) const {
  std::lock_guard lock(mu_);
  auto it = est_.find(variant);
  return it == est_.end() ? 0 : it->second.size();
}

bool Collector::Gone(const std::string& variant) const {
  std::lock_guard lock(mu_);
  auto it = gone_.find(variant);
  return it != gone_.end() && it->second;
}

std::map<std::uint64_t, double> Collector::Truth(int channel, int deriv) const {
  std::lock_guard lock(mu_);
  std::map<std::uint64_t, double> out;
  for (const auto& [seq, g] : truth_by_seq_)
    if (channel < g.count) out[seq] = g.channels[channel].d[deriv];
  return out;
}

std::optional<derivlab_msg_ServiceHealth> Collector::Health(const std::string& service) const {
  std::lock_guard lock(mu_);
  auto it = health_by_service_.find(service);
  if (it == health_by_service_.end()) return std::nullopt;
  return it->second;
}

std::string CheckContiguous(const std::vector<std::uint64_t>& seqs) {
  for (std::size_t i = 1; i < seqs.size(); ++i) {
    if (seqs[i] != seqs[i - 1] + 1) {
      std::ostringstream os;
      os << "after " << seqs[i - 1] << " (index " << i - 1 << ") came " << seqs[i];
      return os.str();
    }
  }
  return "";
}

int BestShift(const std::vector<Est>& est, const std::map<std::uint64_t, double>& truth,
              int max_shift) {
  int best = -1;
  double best_err = std::numeric_limits<double>::infinity();
  for (int s = 0; s <= max_shift; ++s) {
    double sum = 0;
    int n = 0;
    for (const auto& e : est) {
      if (e.status != derivlab_msg_ESTIMATE_READY || e.source_seq < static_cast<std::uint64_t>(s)) continue;
      auto it = truth.find(e.source_seq - s);
      if (it == truth.end()) continue;
      sum += (e.value - it->second) * (e.value - it->second);
      ++n;
    }
    if (n > 0 && sum / n < best_err) {
      best_err = sum / n;
      best = s;
    }
  }
  return best;
}

}  // namespace derivlab::labtest

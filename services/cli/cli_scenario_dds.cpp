// The distributed run of `derivlab scenario` (see cli_scenario_dds.h). Not a subcommand itself.
#include "cli_scenario_dds.h"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <cstring>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "derivlab/dds/qos.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/msg/topics.h"

extern char** environ;

namespace derivlab::cli {
namespace {

namespace pd = derivlab::pendulum;

/// A service process started here; stopped only by its own pid.
class Service {
 public:
  Service(const std::filesystem::path& exe, const std::filesystem::path& config,
          const std::filesystem::path& log) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::string e = exe.string(), c = config.string();
    char* argv[] = {e.data(), const_cast<char*>("--config"), c.data(), nullptr};
    const int rc = posix_spawn(&pid_, e.c_str(), &fa, nullptr, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot start " + e + ": " + std::strerror(rc));
  }
  int Wait(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    int status = 0;
    while (pid_ > 0 && std::chrono::steady_clock::now() < end) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    Stop();
    return -2;
  }
  ~Service() { Stop(); }

 private:
  void Stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    for (int i = 0; i < 150 && waitpid(pid_, nullptr, WNOHANG) != pid_; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (waitpid(pid_, nullptr, WNOHANG) == 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    pid_ = -1;
  }
  pid_t pid_ = -1;
};

struct Variant {
  const char* id;
  bool on_x;
  int deriv;
  int n;
};

}  // namespace

DistributedResult RunDistributedScenario(const pd::PendulumFaults& faults, std::uint64_t seed,
                                         bool compensate, const std::filesystem::path& dir,
                                         const std::filesystem::path& bin_dir) {
  std::ofstream(dir / "diagnosis.textproto")
      << "x_variant: \"diag-x\"\nphi_variant: \"diag-phi\"\ntime_offset_s: -2.0\nduration_s: 600\n";
  std::ofstream(dir / "controller.textproto")
      << "x_variant: \"vel-x\"\nphi_variant: \"vel-phi\"\nbackup_x_variant: \"vel-x-slow\"\n"
         "backup_phi_variant: \"vel-phi-slow\"\ntime_offset_s: -2.0\nestimate_timeout_s: 1.0\n"
         "report_wait_s: 20\nduration_s: 600\ncompensate: "
      << (compensate ? "true" : "false") << "\n";
  Service diagnosis(bin_dir / "derivlab-diagnosis", dir / "diagnosis.textproto", dir / "diagnosis.log");
  Service controller(bin_dir / "derivlab-controller", dir / "controller.textproto", dir / "controller.log");

  dds::Participant p;
  dds::Writer<derivlab_msg_Measurement> meas(p, dds::SensorStreamQos(1e-3, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_Estimate> est(p, dds::EstimateQos(1e-3, dds::Delivery::kLossless));
  dds::Reader<derivlab_msg_ControlCommand> commands(p, dds::CommandQos(10.0));
  dds::Reader<derivlab_msg_FaultReport> reports(p, dds::ControlQos());
  DistributedResult r;
  if (!meas.WaitForReaders(2, 60.0) || !est.WaitForReaders(2, 60.0) || !commands.WaitForWriters(1, 60.0)) {
    r.failure = "derivlab-diagnosis and derivlab-controller did not match within 60 s (see their logs in " +
                dir.string() + ")";
    return r;
  }
  pd::PlantConfig pc;
  pc.faults = faults;
  pc.sensors.seed = seed;
  pc.initial.t_s = -2.0;
  pc.initial.x_m = 0.6;
  pd::PendulumPlant plant(pc);
  const std::vector<Variant> variants{{"diag-x", true, 1, 160},   {"diag-phi", false, 2, 160},
                                      {"vel-x", true, 1, 50},     {"vel-phi", false, 1, 50},
                                      {"vel-x-slow", true, 1, 80}, {"vel-phi-slow", false, 1, 80}};
  std::vector<StreamingEstimator> bank;
  for (const auto& v : variants) bank.emplace_back(StreamConfig{2, v.n, 1e-3, EvalPoint::End()});
  const double t_end = 2.1 + 5.0;
  r.cart_min_m = r.cart_max_m = plant.truth().x_m;
  for (std::uint64_t k = 0;; ++k) {
    const pd::Measurement m = plant.Measure();
    const double t_plant = static_cast<double>(k) * 1e-3;
    derivlab_msg_Measurement mm{};
    msg::SetName(mm.source, "plant");
    mm.seq = k;
    mm.t_s = t_plant;
    mm.ts_s = 1e-3;
    mm.count = 2;
    msg::SetName(mm.channels[0].name, "x");
    mm.channels[0].value = m.x_m;
    msg::SetName(mm.channels[1].name, "phi");
    mm.channels[1].value = m.phi_rad;
    mm.pub_time_ns = dds::WallTimeNs();
    meas.Write(mm);
    for (std::size_t i = 0; i < variants.size(); ++i) {
      const Estimate& e = bank[i].Update(m.t_s, variants[i].on_x ? m.x_m : m.phi_rad);
      derivlab_msg_Estimate s{};
      msg::SetName(s.variant_id, variants[i].id);
      msg::SetName(s.channel, variants[i].on_x ? "x" : "phi");
      msg::SetName(s.estimator, "scenario");
      msg::SetName(s.source, "plant");
      s.seq = k + 1;
      s.source_seq = k;
      s.sample_t_s = s.eval_t_s = t_plant;
      s.deriv = static_cast<std::uint8_t>(variants[i].deriv);
      s.order = 2;
      s.window_s = variants[i].n * 1e-3;
      s.eval_offset_s = s.window_s;
      for (int j = 0; j <= 2; ++j) s.d[j] = e.d[j];
      s.value = e.d[variants[i].deriv];
      s.status = e.ready() ? derivlab_msg_ESTIMATE_READY : derivlab_msg_ESTIMATE_NOT_READY;
      s.pub_time_ns = dds::WallTimeNs();
      est.Write(s);
    }
    std::optional<derivlab_msg_ControlCommand> cmd;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!cmd && std::chrono::steady_clock::now() < deadline) {
      commands.Take([&](const derivlab_msg_ControlCommand& c, const dds::SampleInfo& info) {
        if (info.valid_data && c.step == k) cmd = c;
      });
      if (!cmd) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    reports.Take([&](const derivlab_msg_FaultReport& f, const dds::SampleInfo& info) {
      if (!info.valid_data) return;
      r.have_report = true;
      r.kind = f.kind;
      r.estimate = f.estimate;
      r.r1_mean = f.r1_mean;
      r.r1_var = f.r1_var;
      r.r2_mean = f.r2_mean;
      r.r2_var = f.r2_var;
      r.xdev_mean = f.xdev_mean;
      r.xdev_var = f.xdev_var;
      r.r1_var_predicted = f.r1_var_predicted;
      r.r2_var_predicted = f.r2_var_predicted;
      r.xdev_var_predicted = f.xdev_var_predicted;
      r.decision_t_s = f.decision_t_s;
    });
    if (!cmd) {
      r.timed_out = true;
      r.failure = "no control command for step " + std::to_string(k) + " within 60 s";
      break;
    }
    r.t_s.push_back(m.t_s);
    r.x_true.push_back(plant.truth().x_m);
    r.phi_true.push_back(plant.truth().phi_rad);
    r.x_meas.push_back(m.x_m);
    r.u_cmd.push_back(cmd->u);
    if (m.t_s >= t_end - 2.0 - 1e-9) {
      r.max_abs_phi_last_2s = std::max(r.max_abs_phi_last_2s, std::abs(pd::WrapAngle(plant.truth().phi_rad)));
    }
    if (cmd->mode == derivlab_msg_MODE_STOP) {
      r.completed = true;
      break;
    }
    if (plant.Step({cmd->u, cmd->u_dot}) == pd::StepStatus::kRailHit) {
      r.rail_hit = true;
      r.failure = "the cart hit the rail at t = " + std::to_string(plant.truth().t_s) + " s";
      break;
    }
    r.cart_min_m = std::min(r.cart_min_m, plant.truth().x_m);
    r.cart_max_m = std::max(r.cart_max_m, plant.truth().x_m);
  }
  r.final_angle_rad = pd::WrapAngle(plant.truth().phi_rad);
  r.controller_exit = controller.Wait(r.completed ? 30.0 : 2.0);
  r.diagnosis_exit = diagnosis.Wait(r.have_report ? 30.0 : 2.0);
  return r;
}

}  // namespace derivlab::cli

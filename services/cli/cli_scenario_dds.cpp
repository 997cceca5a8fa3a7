// The distributed run of `derivlab scenario` (see cli_scenario_dds.h). Not a subcommand itself.
#include "cli_scenario_dds.h"

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "derivlab/dds/qos.h"
#include "derivlab/process/child.h"
#include "derivlab/msg/topics.h"
#include "derivlab/pendulum/diagnosis.h"

#include <nlohmann/json.hpp>

namespace derivlab::cli {
namespace {

namespace pd = derivlab::pendulum;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTs = 1e-3;
constexpr double kTimeOffset = -2.0;  // scenario time = plant time - 2 s (the side-step starts at -2)

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

/// What this process heard about one plant step.
struct StepData {
  bool meas = false, truth = false, cmd = false;
  double x_m = kNaN, phi_m = kNaN;
  double x = kNaN, phi = kNaN, alpha = kNaN;
  double u = kNaN;
  int mode = -1;
  double diag_xd = kNaN, diag_pd = kNaN, diag_pdd = kNaN, fig_pdd = kNaN;
};

int PhaseOfMode(int mode) {
  switch (mode) {
    case derivlab_msg_MODE_SIDESTEP: return static_cast<int>(pd::Phase::kSideStep);
    case derivlab_msg_MODE_SWING_UP: return static_cast<int>(pd::Phase::kSwingUp);
    case derivlab_msg_MODE_STABILIZE:
    case derivlab_msg_MODE_STOP: return static_cast<int>(pd::Phase::kStabilise);
    default: return static_cast<int>(pd::Phase::kHold);
  }
}

const char* ModeName(int mode) {
  switch (mode) {
    case derivlab_msg_MODE_IDLE: return "idle (hold / safe stop)";
    case derivlab_msg_MODE_SIDESTEP: return "side-step";
    case derivlab_msg_MODE_SWING_UP: return "swing-up";
    case derivlab_msg_MODE_STABILIZE: return "stabilise";
    case derivlab_msg_MODE_STOP: return "stop";
    default: return "waiting";
  }
}

pd::FaultKind KindOf(int k) {
  switch (k) {
    case derivlab_msg_FAULT_ACTUATOR: return pd::FaultKind::kActuator;
    case derivlab_msg_FAULT_X_OFFSET: return pd::FaultKind::kXOffset;
    case derivlab_msg_FAULT_PHI_OFFSET: return pd::FaultKind::kPhiOffset;
    default: return pd::FaultKind::kNone;
  }
}

ServiceOutcome Outcome(process::ChildProcess& c) {
  ServiceOutcome o;
  o.name = c.name();
  if (const auto& r = c.result()) {
    o.exit_code = r->exit_code;
    o.term_signal = r->term_signal;
    o.failed = r->failed;
    o.description = r->Describe();
  }
  o.last_log_lines = c.TailLog(8);
  return o;
}

}  // namespace

std::string PlantConfigText(const DistributedSpec& s, int measurement_readers, int truth_readers) {
  std::ostringstream o;
  o << "# written by derivlab scenario\nname: \"plant\"\nts_s: 0.001\n"
    << "pacing: " << (s.realtime ? "REALTIME" : "LOCKSTEP") << "\n"
    // Lockstep ends with the controller's MODE_STOP at 9.1 s; the duration is a backstop.
    << "duration_s: " << (s.realtime ? 9.6 : 12.0) << "\n"
    << "wait_for_subscribers: " << measurement_readers << "\n"
    << "wait_for_truth_subscribers: " << truth_readers << "\n"
    << "start_timeout_s: 60\ncontroller: \"controller\"\ncommand_timeout_s: 30\nhealth_period_s: 1\n"
    << "noise { seed: " << s.seed << " }\npendulum {";
  if (s.faults.actuator_gain != 1.0) o << " actuator_gain: " << Num(s.faults.actuator_gain);
  if (s.faults.x_offset_m != 0.0) o << " x_offset_m: " << Num(s.faults.x_offset_m);
  if (s.faults.phi_offset_rad != 0.0) o << " phi_offset_rad: " << Num(s.faults.phi_offset_rad);
  o << " }\n";
  return o.str();
}

std::string EstimatorConfigText(const DistributedSpec& s) {
  std::ostringstream o;
  o << "# written by derivlab scenario: the diagnosis' M = 2, T = 0.16 s variants, the LQR's velocity\n"
       "# variants and a second phi'' window for Fig. 4\n"
    << "name: \"est\"\nts_s: 0.001\nsource: \"plant\"\nhistory_s: 0.2\nstartup_timeout_s: 60\n"
    << "lossless: " << (s.realtime ? "false" : "true") << "\n"
    << "variant { id: \"diag-x\" channel: \"x\" deriv: 1 order: 2 window_s: 0.16 at: \"end\" }\n"
    << "variant { id: \"diag-phi\" channel: \"phi\" deriv: 2 order: 2 window_s: 0.16 at: \"end\" }\n"
    << "variant { id: \"vel-x\" channel: \"x\" deriv: 1 order: " << s.velocity_order
    << " window_s: " << Num(s.velocity_window_s) << " at: \"end\" }\n"
    << "variant { id: \"vel-phi\" channel: \"phi\" deriv: 1 order: " << s.velocity_order
    << " window_s: " << Num(s.velocity_window_s) << " at: \"end\" }\n"
    << "variant { id: \"fig4-phi\" channel: \"phi\" deriv: 2 order: 2 window_s: 0.08 at: \"end\" }\n";
  return o.str();
}

std::string BackupEstimatorConfigText(const DistributedSpec& s) {
  std::ostringstream o;
  o << "# written by derivlab scenario: the controller's backup velocity variants (M = 2, T = 0.08 s)\n"
    << "name: \"est-backup\"\nts_s: 0.001\nsource: \"plant\"\nhistory_s: 0.2\nstartup_timeout_s: 60\n"
    << "lossless: " << (s.realtime ? "false" : "true") << "\n"
    << "variant { id: \"vel-x-slow\" channel: \"x\" deriv: 1 order: 2 window_s: 0.08 at: \"end\" }\n"
    << "variant { id: \"vel-phi-slow\" channel: \"phi\" deriv: 1 order: 2 window_s: 0.08 at: \"end\" }\n";
  return o.str();
}

std::string DiagnosisConfigText(const DistributedSpec&) {
  return "# written by derivlab scenario\nname: \"diagnosis\"\nsource: \"plant\"\nx_variant: \"diag-x\"\n"
         "phi_variant: \"diag-phi\"\ntime_offset_s: -2.0\nwindow_s: 0.16\nexit_after_report: true\n"
         "duration_s: 600\n";
}

std::string ControllerConfigText(const DistributedSpec& s) {
  std::ostringstream o;
  o << "# written by derivlab scenario\nname: \"controller\"\nsource: \"plant\"\n"
    << "x_variant: \"vel-x\"\nphi_variant: \"vel-phi\"\n";
  if (s.backup) o << "backup_x_variant: \"vel-x-slow\"\nbackup_phi_variant: \"vel-phi-slow\"\n";
  o << "time_offset_s: -2.0\ncompensate: " << (s.compensate ? "true" : "false") << "\n"
    << "estimate_timeout_s: 1.0\nestimate_deadline_s: 0.5\n"
    << "report_wait_s: " << (s.realtime ? 0 : 5) << "\n"
    // Lockstep: the step of the diagnosis' decision (t = -0.22 s) waits for its report, so the
    // compensation starts at the same step in every run.
    << (s.realtime ? "" : "report_due_t_s: -0.22\n")
    << "wait_for_estimate_writers: " << (s.backup ? 2 : 1) << "\nstart_timeout_s: 60\nduration_s: 600\n";
  return o.str();
}

std::string MonitorConfigText(const DistributedSpec& s) {
  std::ostringstream o;
  // The delay is fitted over the whole run (the stabilisation alone is too quiet to show one).
  o << "# written by derivlab scenario\nname: \"monitor\"\nts_s: 0.001\nsource: \"plant\"\n"
    << "out: \"" << (s.dir / "monitor").string() << "\"\n"
    << "delay_window_s: 9\ndelay_search_min_s: -0.1\ndelay_search_max_s: 0.3\nrecord_s: 10\nplot_last_s: 2\n"
    << "plots: " << (s.monitor_plots ? "true" : "false") << "\nprint_table: false\nstartup_timeout_s: 60\n";
  return o.str();
}

DistributedResult RunDistributedScenario(const DistributedSpec& spec, const pd::LabDesigns& designs) {
  const auto& dir = spec.dir;
  const std::string uri = [] {
    const char* e = std::getenv("CYCLONEDDS_URI");
    return std::string(e ? e : "");
  }();
  const std::vector<std::string> env{"DERIVLAB_DOMAIN=" + std::to_string(spec.domain)};
  auto write = [&](const std::string& file, const std::string& text) {
    std::ofstream f(dir / file);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + (dir / file).string());
  };
  const int estimators = spec.backup ? 2 : 1;
  write("est.textproto", EstimatorConfigText(spec));
  if (spec.backup) write("est-backup.textproto", BackupEstimatorConfigText(spec));
  write("diagnosis.textproto", DiagnosisConfigText(spec));
  write("controller.textproto", ControllerConfigText(spec));
  // Measurement readers: estimators, diagnosis, controller and this process; truth: this process.
  if (spec.monitor) write("monitor.textproto", MonitorConfigText(spec));
  write("plant.textproto", PlantConfigText(spec, estimators + 3, spec.monitor ? 2 : 1));

  dds::Participant p(static_cast<dds_domainid_t>(spec.domain));
  dds::Reader<derivlab_msg_Measurement> meas(p, dds::SensorStreamQos(kTs, dds::Delivery::kLossless));
  dds::Reader<derivlab_msg_GroundTruth> truth(p, dds::SensorStreamQos(kTs, dds::Delivery::kLossless));
  dds::Reader<derivlab_msg_Estimate> est(p, dds::EstimateQos(kTs, dds::Delivery::kLossless));
  dds::Reader<derivlab_msg_ControlCommand> commands(p, dds::CommandQos(10.0));
  dds::Reader<derivlab_msg_FaultReport> reports(p, dds::ControlQos());

  auto spec_of = [&](const std::string& name, const std::string& exe, const std::string& cfg) {
    process::ProcessSpec ps;
    ps.name = name;
    ps.executable = (spec.bin_dir / exe).string();
    ps.args = {"--config", (dir / cfg).string()};
    ps.env = env;
    return ps;
  };
  DistributedResult out;
  const auto t_start = Clock::now();
  std::vector<std::unique_ptr<process::ChildProcess>> children;
  std::map<std::string, process::ChildProcess*> by_name;
  auto start = [&](const std::string& name, const std::string& exe, const std::string& cfg) {
    children.push_back(std::make_unique<process::ChildProcess>(spec_of(name, exe, cfg), dir / (name + ".log"), uri));
    by_name[name] = children.back().get();
  };
  auto say = [&](const std::string& line) {
    if (spec.progress) std::fprintf(stderr, "[%s] %s\n", spec.label.c_str(), line.c_str());
  };
  bool killed_primary = false;
  // The one that failed first, and why (its exit and its last log lines).
  auto first_failure = [&](bool startup = false) -> process::ChildProcess* {
    for (auto& c : children) {
      if (c->Running()) continue;
      const auto& r = c->result();
      if (startup) return c.get();  // nothing may end before the plant even started
      // Expected ends: diagnosis after its report, controller after MODE_STOP (0) or a
      // hold/safe stop (1: an outcome, not a crash), the plant with 0 (stop) or 1 (rail hit).
      if (c->name() == "controller" && r->exit_code == 1) continue;
      if (c->name() == "plant" && r->exit_code == 1) continue;
      if (c->name() == "est" && killed_primary) continue;  // killed on purpose
      if (r->failed) return c.get();
    }
    return nullptr;
  };

  if (spec.monitor) start("monitor", "derivlab-monitor", "monitor.textproto");
  start("est", "derivlab-estimator", "est.textproto");
  if (spec.backup) start("est-backup", "derivlab-estimator", "est-backup.textproto");
  start("diagnosis", "derivlab-diagnosis", "diagnosis.textproto");
  start("controller", "derivlab-controller", "controller.textproto");
  say("started " + std::to_string(children.size()) + " processes on DDS domain " + std::to_string(spec.domain) +
      " (logs in " + dir.string() + "); waiting for discovery");
  // The controller offers its command writer once it matched the estimators: then the plant
  // may start (it waits for every measurement reader and the command writer itself).
  const auto ready_by = Clock::now() + std::chrono::seconds(60);
  while (commands.matched() < 1 || est.matched() < static_cast<std::uint32_t>(estimators) ||
         reports.matched() < 1) {
    if (process::ChildProcess* f = first_failure(true)) {
      out.failed_name = f->name();
      out.failed_service = f->name() + " ended during start-up: " + f->result()->Describe();
      break;
    }
    if (Clock::now() >= ready_by) {
      out.failed_service = "start-up: the services did not match within 60 s (commands " +
                           std::to_string(commands.matched()) + "/1, estimators " + std::to_string(est.matched()) +
                           "/" + std::to_string(estimators) + ", diagnosis " + std::to_string(reports.matched()) + "/1)";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (out.failed_service.empty()) start("plant", "derivlab-plant", "plant.textproto");

  std::vector<StepData> steps;
  auto at = [&](std::uint64_t k) -> StepData& {
    if (k >= steps.size()) steps.resize(k + 1);
    return steps[k];
  };
  std::optional<derivlab_msg_FaultReport> report;
  int last_mode = -1;
  std::uint64_t last_truth = 0;
  auto last_progress = Clock::now();
  std::uint64_t progress_steps = 0;
  auto pump = [&] {
    int n = 0;
    n += meas.Take([&](const derivlab_msg_Measurement& m, const dds::SampleInfo& i) {
      if (!i.valid_data) return;
      StepData& s = at(m.seq);
      s.meas = true;
      for (int c = 0; c < m.count && c < derivlab_msg_MAX_CHANNELS; ++c) {
        const auto name = msg::GetName(m.channels[c].name);
        if (name == "x") s.x_m = m.channels[c].value;
        if (name == "phi") s.phi_m = m.channels[c].value;
      }
    });
    n += truth.Take([&](const derivlab_msg_GroundTruth& g, const dds::SampleInfo& i) {
      if (!i.valid_data) return;
      StepData& s = at(g.seq);
      s.truth = true;
      last_truth = std::max(last_truth, g.seq);
      for (int c = 0; c < g.count && c < derivlab_msg_MAX_CHANNELS; ++c) {
        const auto name = msg::GetName(g.channels[c].name);
        const auto& ch = g.channels[c];
        if (name == "x" && ch.count >= 1) s.x = ch.d[0];
        if (name == "phi" && ch.count >= 1) s.phi = ch.d[0];
        if (name == "phi" && ch.count >= 3) s.alpha = ch.d[2];
      }
    });
    n += est.Take([&](const derivlab_msg_Estimate& e, const dds::SampleInfo& i) {
      if (!i.valid_data) return;
      const bool ok = e.status == derivlab_msg_ESTIMATE_READY || e.status == derivlab_msg_ESTIMATE_DEGRADED;
      if (!ok) return;
      const auto id = msg::GetName(e.variant_id);
      StepData& s = at(e.source_seq);
      if (id == "diag-x") s.diag_xd = e.d[1];
      else if (id == "diag-phi") {
        s.diag_pd = e.d[1];
        s.diag_pdd = e.d[2];
      } else if (id == "fig4-phi") s.fig_pdd = e.d[2];
    });
    n += commands.Take([&](const derivlab_msg_ControlCommand& c, const dds::SampleInfo& i) {
      if (!i.valid_data) return;
      StepData& s = at(c.step);
      s.cmd = true;
      s.u = c.u;
      s.mode = c.mode;
      if (c.mode != last_mode) {
        say("t = " + Num(std::round((c.step * kTs + kTimeOffset) * 1000) / 1000) + " s: phase " + ModeName(c.mode));
        last_mode = c.mode;
      }
    });
    reports.Take([&](const derivlab_msg_FaultReport& f, const dds::SampleInfo& i) {
      if (!i.valid_data || report) return;
      report = f;
      say("fault report from " + std::string(msg::GetName(f.source)) + ": " + pd::ToString(KindOf(f.kind)) +
          (f.kind != derivlab_msg_FAULT_NONE ? " " + Num(f.estimate) : std::string()) + " (decided at t = " +
          Num(f.decision_t_s) + " s)");
    });
    return n;
  };

  process::ChildProcess* plant = out.failed_service.empty() ? by_name["plant"] : nullptr;
  while (plant != nullptr) {
    const int n = pump();
    const bool plant_running = plant->Running();
    if (!plant_running) break;
    if (process::ChildProcess* f = first_failure()) {
      out.failed_name = f->name();
      out.failed_service = f->name() + " failed while the plant ran: " + f->result()->Describe();
      break;
    }
    if (!killed_primary && std::isfinite(spec.kill_primary_at_s) && last_truth * kTs >= spec.kill_primary_at_s) {
      killed_primary = true;
      by_name["est"]->Signal(SIGKILL);
      say("killed the primary estimator process est (pid " + std::to_string(by_name["est"]->pid()) +
          ") with SIGKILL at plant time " + Num(last_truth * kTs) + " s");
      out.result.events.push_back("t=" + Num(last_truth * kTs + kTimeOffset) +
                                  " SIGKILL to the primary estimator process est (pid " +
                                  std::to_string(by_name["est"]->pid()) + ")");
    }
    if (Clock::now() - last_progress >= std::chrono::seconds(1)) {
      const double dt = std::chrono::duration<double>(Clock::now() - last_progress).count();
      say("plant t = " + Num(std::round(last_truth * kTs * 100) / 100) + " s (scenario t = " +
          Num(std::round((last_truth * kTs + kTimeOffset) * 100) / 100) + " s), phase " + ModeName(last_mode) + ", " +
          std::to_string(static_cast<long>((last_truth - progress_steps) / dt)) + " steps/s");
      last_progress = Clock::now();
      progress_steps = last_truth;
    }
    if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // The plant ended (or a service failed): collect what is still on its way, then the exits.
  const auto drain_until = Clock::now() + std::chrono::milliseconds(500);
  while (Clock::now() < drain_until) {
    if (pump() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // A plant that stopped with an error (rail hit, command timeout) leaves the controller waiting
  // for samples that will not come: do not wait long for it.
  const bool failed_early = !out.failed_service.empty() || (plant != nullptr && plant->result() &&
                                                            plant->result()->exit_code != 0);
  for (const char* name : {"controller", "diagnosis"}) {
    auto it = by_name.find(name);
    if (it != by_name.end()) it->second->Wait(failed_early ? 1.0 : 10.0, 3.0);
  }
  for (auto& c : children) {
    // Estimators and the monitor run until stopped (the monitor writes its report then);
    // anything else left is stopped here.
    c->Stop(c->name() == "monitor" ? 20.0 : 5.0);
  }
  pump();
  out.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  for (auto& c : children) {
    out.services.push_back(Outcome(*c));
    // An estimator we stopped at the end (SIGTERM) is fine; the primary we killed on purpose too.
    if (c->name() == "est" && killed_primary) out.services.back().failed = false;
  }
  if (out.failed_service.empty()) {
    for (auto& s : out.services) {
      const bool outcome_exit = (s.name == "controller" || s.name == "plant") && s.exit_code == 1;
      if (s.failed && !outcome_exit) {
        out.failed_name = s.name;
        out.failed_service = s.name + ": " + s.description;
        break;
      }
    }
  }

  if (spec.monitor) {
    try {
      std::ifstream in(dir / "monitor" / "report.json");
      if (!in) throw std::runtime_error("no " + (dir / "monitor" / "report.json").string());
      const auto j = nlohmann::json::parse(in);
      for (const auto& v : j.at("variants")) {
        MonitoredVariant m;
        m.id = v.value("id", "");
        m.channel = v.value("channel", "");
        m.deriv = v.value("deriv", 0);
        m.order = v.value("order", 0);
        m.window_s = v.value("window_s", 0.0);
        auto num = [&](const char* k) { return v.contains(k) && v[k].is_number() ? v[k].get<double>() : kNaN; };
        m.delay_measured_s = num("delay_measured_s");
        m.delay_predicted_s = num("delay_predicted_s");
        m.rmse = num("rmse");
        m.noise_std_measured = num("noise_std_measured");
        m.received = v.value("received", 0ull);
        out.monitored.push_back(m);
      }
      std::sort(out.monitored.begin(), out.monitored.end(),
                [](const auto& a, const auto& b) { return a.id < b.id; });
    } catch (const std::exception& e) {
      out.monitor_note = std::string("no monitor table: ") + e.what();
    }
  }

  // --- the result, in the shape of the in-process simulation's ---
  pd::ScenarioResult& r = out.result;
  const pd::PendulumParams params;
  pd::DiagnosisConfig dcfg;
  pd::SideStepDiagnosis diag(params, designs.side_step, pd::SensorSpec{}, dcfg);
  r.diagnosis = dcfg;
  r.figure_windows_s = {0.08, 0.16};
  r.alpha_hat.assign(2, {});
  r.side_step_summary = designs.side_step.report().Summary("side-step");
  r.swing_up_summary = designs.swing_up.report().Summary("swing-up");
  r.velocity_source = "vel-x/vel-phi (M = " + std::to_string(spec.velocity_order) + ", T = " +
                      Num(spec.velocity_window_s) + " s)";
  const double lqr_start = designs.swing_up.end_s();
  const double t_end = designs.swing_up.end_s() + 5.0;
  std::size_t n = 0;
  while (n < steps.size() && steps[n].truth) ++n;  // the contiguous run of observed steps
  out.steps = n;
  double mx = 0, sq = 0, cart_sq = 0;
  int nq = 0, cart_n = 0;
  double settle = kNaN;
  const double x_ref = designs.swing_up.X(designs.swing_up.end_s());
  r.cart_min_m = r.cart_max_m = n > 0 ? steps[0].x : 0.0;
  int final_mode = -1;
  for (std::size_t k = 0; k < n; ++k) {
    const StepData& s = steps[k];
    const double t = static_cast<double>(k) * kTs + kTimeOffset;
    r.t_s.push_back(t);
    r.x_m_true.push_back(s.x);
    r.phi_true.push_back(s.phi);
    r.x_meas.push_back(s.x_m);
    r.phi_meas.push_back(s.phi_m);
    r.u_cmd.push_back(s.u);
    r.alpha_true.push_back(s.alpha);
    r.alpha_star.push_back(t <= designs.side_step.end_s() ? designs.side_step.Alpha(t) : 0.0);
    r.alpha_hat[0].push_back(s.fig_pdd);
    r.alpha_hat[1].push_back(s.diag_pdd);
    r.phase.push_back(PhaseOfMode(s.mode));
    if (s.cmd) final_mode = s.mode;
    if (s.meas && std::isfinite(s.diag_xd) && std::isfinite(s.diag_pd) && std::isfinite(s.diag_pdd)) {
      diag.Add(t, s.x_m, s.phi_m, s.diag_xd, s.diag_pd, s.diag_pdd);
    }
    r.cart_min_m = std::min(r.cart_min_m, s.x);
    r.cart_max_m = std::max(r.cart_max_m, s.x);
    const double a = std::abs(pd::WrapAngle(s.phi));
    if (t >= lqr_start) {
      r.max_abs_angle_stabilise_rad = std::max(r.max_abs_angle_stabilise_rad, a);
      cart_sq += (s.x - x_ref) * (s.x - x_ref);
      ++cart_n;
      if (a >= 0.05) settle = kNaN;
      else if (std::isnan(settle)) settle = t - lqr_start;
    }
    if (t >= t_end - 2.0 - 1e-9) {
      mx = std::max(mx, a);
      sq += a * a;
      ++nq;
    }
  }
  r.settle_time_s = settle;
  // A run that ended (rail hit) before the last 2 s has no figures for them.
  r.max_abs_angle_last_s_rad = nq > 0 ? mx : kNaN;
  r.rms_angle_last_s_rad = nq > 0 ? std::sqrt(sq / nq) : kNaN;
  r.rms_cart_stabilise_m = cart_n > 0 ? std::sqrt(cart_sq / cart_n) : 0.0;
  r.final_angle_rad = n > 0 ? pd::WrapAngle(steps[n - 1].phi) : 0.0;
  r.residuals = diag.Residuals();
  pd::FaultReport local = diag.Decide();
  r.report = local;
  if (report) {
    out.have_report = true;
    pd::FaultReport& sr = out.service_report;
    sr.valid = true;
    sr.kind = KindOf(report->kind);
    sr.estimate = report->kind == derivlab_msg_FAULT_NONE ? 0.0 : report->estimate;
    sr.decided_at_s = report->decision_t_s;
    // The decision is the diagnosis process's (the controller acted on it); the statistics
    // are this process's recomputation from the same estimates, for the report's table.
    r.report.valid = true;
    r.report.kind = sr.kind;
    r.report.estimate = sr.estimate;
    r.report.decided_at_s = sr.decided_at_s;
    r.report.reason = std::string("derivlab-diagnosis: ") + pd::ToString(sr.kind) +
                      (local.valid && local.kind == sr.kind ? "; the recomputation here from the same estimates agrees"
                                                            : std::string("; the recomputation here says ") +
                                                                  (local.valid ? pd::ToString(local.kind) : "undecided") +
                                                                  " (" + local.reason + ")");
    r.report_received = true;
  } else {
    r.report.reason = "no fault report from derivlab-diagnosis; recomputation here: " + local.reason;
  }
  // Events: the controller's own timeline from its log.
  if (auto it = by_name.find("controller"); it != by_name.end()) {
    std::ifstream in(it->second->log());
    std::string line;
    while (std::getline(in, line)) {
      // "HH:MM:SS.mmm [controller] level: message"
      const auto b = line.find("] ");
      if (b == std::string::npos) continue;
      std::string m = line.substr(b + 2);
      if (const auto c = m.find(": "); c != std::string::npos && c < 10) m = m.substr(c + 2);
      if (m.find(" reader: ") != std::string::npos || m.find(" writer: ") != std::string::npos ||
          m.rfind("LQR gain", 0) == 0) {
        continue;  // DDS status lines and the start-up summary
      }
      bool keep = m.rfind("t=", 0) == 0;
      for (const char* key : {"switching", "safe stop", "deadline", "liveliness", "no live writer", "finished"}) {
        keep = keep || m.find(key) != std::string::npos;
      }
      if (keep) r.events.push_back("controller: " + m);
    }
  }
  const ServiceOutcome* plant_out = nullptr;
  const ServiceOutcome* ctrl_out = nullptr;
  for (const auto& s : out.services) {
    if (s.name == "plant") plant_out = &s;
    if (s.name == "controller") ctrl_out = &s;
  }
  if (plant_out != nullptr && plant_out->exit_code == 1) {
    std::ifstream in(dir / "plant.log");
    std::string line;
    while (std::getline(in, line)) {
      if (line.find("hit the rail") == std::string::npos) continue;
      r.rail_hit = true;
      const auto b = line.find("cart hit");
      r.events.push_back("plant: " + (b != std::string::npos ? line.substr(b) : line));
    }
  }
  r.final_phase = final_mode == derivlab_msg_MODE_STOP || final_mode == derivlab_msg_MODE_STABILIZE ?
                      pd::Phase::kStabilise :
                  final_mode == derivlab_msg_MODE_SWING_UP ? pd::Phase::kSwingUp :
                  final_mode == derivlab_msg_MODE_SIDESTEP ? pd::Phase::kSideStep : pd::Phase::kHold;
  const double t_last = r.t_s.empty() ? -2.0 : r.t_s.back();
  std::ostringstream why;
  if (!out.failed_service.empty()) {
    why << "failure: " << out.failed_service;
  } else if (r.rail_hit) {
    why << "failure: the cart hit the rail";
  } else if (ctrl_out == nullptr || ctrl_out->exit_code != 0) {
    why << "failure: the controller ended in hold/safe stop (exit " << (ctrl_out ? ctrl_out->exit_code : -1)
        << ", see controller.log)";
  } else if (t_last < t_end - 1e-6 - kTs) {
    why << "failure: stopped early at t = " << t_last << " s";
  } else if (mx >= 0.05) {
    why << "failure: |phi| reached " << mx << " rad in the last 2 s";
  } else {
    why << "success";
    r.success = true;
  }
  r.outcome = why.str();
  return out;
}

}  // namespace derivlab::cli

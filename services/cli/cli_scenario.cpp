// `derivlab scenario`: the inverted pendulum lab of Section V-B (issue 4): diagnostic side-step,
// fault isolation and sizing, compensated swing-up and LQR stabilisation, with a report,
// Fig. 3/4/5-style plots and an optional M = j vs M = j+1 closed-loop A/B run.
//
// By default every part runs as its own process over DDS (cli_scenario_dds.h): derivlab-plant
// (lockstep, or --realtime), two derivlab-estimator processes, derivlab-diagnosis and
// derivlab-controller; this process listens and reports. --in-process runs the same lab in one
// process (derivlab::pendulum::RunScenario, deterministic per seed). Both go through Report().
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_scenario_dds.h"
#include "command.h"
#include "derivlab/process/environment.h"
#include "derivlab/msg/topics.h"
#include "derivlab/pendulum/scenario.h"
#include "derivlab/plot/plot.h"

namespace derivlab::cli {
namespace {

namespace pd = derivlab::pendulum;
using nlohmann::json;

struct ScenarioArgs {
  std::string fault = "none";
  bool no_compensation = false;
  std::uint64_t seed = 1;
  std::string out = "out/scenario";
  bool json_out = false;
  bool realtime = false;
  bool ab = false;
  double ab_window_s = 0.2;
  double ab_kick_rad_s = 1.0;
  bool no_plot = false;
  bool distributed = false;  ///< accepted for old scripts: the distributed run is the default
  bool in_process = false;
  std::optional<int> domain;
  double kill_primary_at_s = std::numeric_limits<double>::quiet_NaN();
  bool no_backup = false;
  bool no_monitor = false;
};

/// What differs between the report of the in-process and the distributed run.
struct ReportExtras {
  std::string mode;           ///< JSON "mode"
  std::string header;         ///< first line of the text report
  std::string healthy_label;  ///< where the fault-free variances come from
  bool ab_tap = false;        ///< the A/B runs had a tap on the pole
  json extra = json::object(); ///< extra JSON members
  std::string text;           ///< extra text lines (before the file list)
  bool ok = true;             ///< false: exit 1 even if the swing-up succeeded (a service failed)
};

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// A number, or null when it is not finite (a figure the run has none of).
json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json StatsJson(const pd::ResidualStats& s) {
  return json{{"mean", s.mean},
              {"var", s.var},
              {"samples", s.samples},
              {"predicted_mean", s.predicted_mean},
              {"predicted_var", s.predicted_var},
              {"predicted_signal_var", s.predicted_signal_var},
              {"predicted_noise_var", s.predicted_noise_var},
              {"mean_threshold", s.mean_threshold},
              {"var_threshold", s.var_threshold},
              {"mean_deviates", s.mean_deviates},
              {"var_deviates", s.var_deviates}};
}

std::string FaultText(const pd::PendulumFaults& f) {
  switch (f.kind()) {
    case pd::FaultKind::kNone: return "none";
    case pd::FaultKind::kActuator: return "actuator f_a = " + Fmt("%.4g", f.actuator_gain);
    case pd::FaultKind::kXOffset: return "x-offset f_x = " + Fmt("%.4g", f.x_offset_m) + " m";
    case pd::FaultKind::kPhiOffset: return "phi-offset f_phi = " + Fmt("%.4g", f.phi_offset_rad) + " rad";
  }
  return "?";
}

double TrueSize(const pd::PendulumFaults& f) {
  switch (f.kind()) {
    case pd::FaultKind::kActuator: return f.actuator_gain;
    case pd::FaultKind::kXOffset: return f.x_offset_m;
    case pd::FaultKind::kPhiOffset: return f.phi_offset_rad;
    default: return 0.0;
  }
}

/// Every `step`-th point of a trace (plots of 9000 points per curve are slow for gnuplot).
std::vector<double> Thin(const std::vector<double>& v, std::size_t step) {
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); i += step) out.push_back(v[i]);
  return out;
}

std::vector<std::string> WriteFigures(const std::filesystem::path& dir, const pd::ScenarioResult& r,
                                      const pd::ScenarioResult* healthy, bool png) {
  // Fig. 4 is the fault-free case, as in the paper.
  const pd::ScenarioResult& f4 = healthy ? *healthy : r;
  std::vector<std::string> files;
  // Fig. 3: r2 with and without the fault (and r1).
  {
    const auto& s = r.residuals;
    std::vector<std::string> names{"t_s", "r1", "r2", "r2_nominal", "x_m_minus_xstar"};
    std::vector<const std::vector<double>*> cols{&s.t_s, &s.r1, &s.r2, &s.r2_nominal, &s.ex};
    std::vector<double> r2h, r1h;
    if (healthy) {
      r2h = healthy->residuals.r2;
      r1h = healthy->residuals.r1;
      names.push_back("r2_fault_free");
      cols.push_back(&r2h);
      names.push_back("r1_fault_free");
      cols.push_back(&r1h);
    }
    plot::WriteCsv(dir / "fig3_residuals.csv", names, cols);
    files.push_back((dir / "fig3_residuals.csv").string());
    if (png) {
      plot::Figure fig{"Fig. 3: residuals during the side-step", {}, 1200, 380};
      plot::Panel p2{"r2(t), eq. (42)", "t [s]", "r2", {}};
      p2.series.push_back({"this run", s.t_s, s.r2, false});
      if (healthy) p2.series.push_back({"fault-free run", s.t_s, r2h, false});
      p2.series.push_back({"fault-free prediction (nominal through the estimators)", s.t_s, s.r2_nominal, false});
      plot::Panel p1{"r1(t), eq. (41)", "t [s]", "r1 [m/s]", {}};
      p1.series.push_back({"this run", s.t_s, s.r1, false});
      if (healthy) p1.series.push_back({"fault-free run", s.t_s, r1h, false});
      fig.panels = {p2, p1};
      plot::WritePng(dir / "fig3_residuals.png", fig);
      files.push_back((dir / "fig3_residuals.png").string());
    }
  }
  // Fig. 4: φ''*_side against its online M = 2 estimates for two windows.
  {
    std::vector<double> t, star, truth;
    std::vector<std::vector<double>> est(f4.alpha_hat.size());
    for (std::size_t i = 0; i < f4.t_s.size(); ++i) {
      if (f4.t_s[i] > 0.0) break;
      t.push_back(f4.t_s[i]);
      star.push_back(f4.alpha_star[i]);
      truth.push_back(f4.alpha_true[i]);
      for (std::size_t k = 0; k < est.size(); ++k) est[k].push_back(f4.alpha_hat[k][i]);
    }
    std::vector<std::string> names{"t_s", "phi_ddot_star", "phi_ddot_true"};
    std::vector<const std::vector<double>*> cols{&t, &star, &truth};
    for (std::size_t k = 0; k < est.size(); ++k) {
      names.push_back("phi_ddot_hat_T" + Fmt("%.3g", f4.figure_windows_s[k]));
      cols.push_back(&est[k]);
    }
    plot::WriteCsv(dir / "fig4_phi_ddot.csv", names, cols);
    files.push_back((dir / "fig4_phi_ddot.csv").string());
    if (png) {
      plot::Figure fig{"Fig. 4: phi'' of the side-step and its M = 2 estimates (fault-free; late by T/2)", {}, 1200, 450};
      plot::Panel p{"", "t [s]", "phi'' [rad/s^2]", {}};
      p.series.push_back({"phi''* (nominal, eq. 37)", Thin(t, 2), Thin(star, 2), false});
      for (std::size_t k = 0; k < est.size(); ++k) {
        p.series.push_back({"estimate " + names[3 + k].substr(14) + " s", Thin(t, 2), Thin(est[k], 2), false});
      }
      fig.panels = {p};
      plot::WritePng(dir / "fig4_phi_ddot.png", fig);
      files.push_back((dir / "fig4_phi_ddot.png").string());
    }
  }
  // Fig. 5: angle and cart position through side-step, swing-up and stabilisation.
  {
    plot::WriteCsv(dir / "fig5_trajectory.csv",
                   {"t_s", "phi_true_rad", "phi_meas_rad", "x_true_m", "x_meas_m", "u_cmd_m_s"},
                   {&r.t_s, &r.phi_true, &r.phi_meas, &r.x_m_true, &r.x_meas, &r.u_cmd});
    files.push_back((dir / "fig5_trajectory.csv").string());
    if (png) {
      plot::Figure fig{"Fig. 5: side-step, swing-up and stabilisation", {}, 1200, 380};
      plot::Panel a{"pole angle (0 = upright, pi = hanging; the swing-up ends at 2 pi, upright)", "t [s]", "phi [rad]", {}};
      a.series.push_back({"phi (true)", Thin(r.t_s, 5), Thin(r.phi_true, 5), false});
      plot::Panel x{"cart position", "t [s]", "x [m]", {}};
      x.series.push_back({"x (true)", Thin(r.t_s, 5), Thin(r.x_m_true, 5), false});
      x.series.push_back({"x_m (measured)", Thin(r.t_s, 5), Thin(r.x_meas, 5), false});
      fig.panels = {a, x};
      plot::WritePng(dir / "fig5_trajectory.png", fig);
      files.push_back((dir / "fig5_trajectory.png").string());
    }
  }
  return files;
}

std::string StatsLine(const char* label, double measured, double predicted, double threshold,
                      bool dev, const char* extra = "") {
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %-18s %12.4e %12.4e %12.4e   %-3s %s\n", label, measured, predicted,
                threshold, dev ? "YES" : "no", extra);
  return buf;
}

void Report(const ScenarioArgs& a, const pd::PendulumFaults& faults, const pd::LabDesigns& designs,
            const pd::ScenarioResult& r, const pd::ScenarioResult& healthy_run, const pd::ScenarioResult* ab_m1,
            const pd::ScenarioResult* ab_m2, const ReportExtras& x, const std::filesystem::path& dir);

/// --domain, else DERIVLAB_DOMAIN; a bad DERIVLAB_DOMAIN is a usage error (exit 2).
int DomainFor(const ScenarioArgs& a) {
  if (a.domain) return *a.domain;
  try {
    return static_cast<int>(process::DomainFromEnv());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

json ServicesJson(const DistributedResult& d) {
  json s = json::object();
  for (const auto& o : d.services) {
    s[o.name] = {{"exit_code", o.exit_code}, {"signal", o.term_signal}, {"failed", o.failed}, {"how", o.description}};
  }
  return s;
}

/// Runs one distributed scenario, with progress on stderr; says which process failed.
DistributedResult RunOne(const DistributedSpec& spec, const pd::LabDesigns& designs) {
  DistributedResult d = RunDistributedScenario(spec, designs);
  if (!d.failed_service.empty()) {
    std::fprintf(stderr, "[%s] FAILED: %s\n", spec.label.c_str(), d.failed_service.c_str());
    for (const auto& s : d.services) {
      if (!s.failed && s.name != d.failed_name) continue;
      std::fprintf(stderr, "[%s] last lines of %s.log (%s):\n", spec.label.c_str(), s.name.c_str(), s.description.c_str());
      for (const auto& l : s.last_log_lines) std::fprintf(stderr, "  %s | %s\n", s.name.c_str(), l.c_str());
    }
  }
  return d;
}

void RunDistributed(const ScenarioArgs& a, const pd::PendulumFaults& faults, const pd::LabDesigns& designs,
                    const pd::ScenarioConfig& cfg, int ab_n, const std::filesystem::path& dir) {
  process::EnsureLoopbackDds();
  DistributedSpec spec;
  spec.faults = faults;
  spec.seed = a.seed;
  spec.compensate = !a.no_compensation;
  spec.realtime = a.realtime;
  spec.domain = DomainFor(a);
  spec.dir = std::filesystem::absolute(dir);
  spec.bin_dir = process::SelfDir();
  spec.backup = !a.no_backup;
  spec.kill_primary_at_s = a.kill_primary_at_s;
  spec.label = "scenario";
  spec.monitor = !a.no_monitor;
  spec.monitor_plots = !a.no_plot && plot::GnuplotAvailable();
  DistributedResult d;
  std::unique_ptr<DistributedResult> ab1, ab2;
  try {
    d = RunOne(spec, designs);
    if (a.ab) {
      // The same closed loop twice more, LQR velocities from M = j = 1 and M = j + 1 = 2 of
      // one window, each in its own folder; one report.
      for (int m : {1, 2}) {
        DistributedSpec s = spec;
        s.velocity_order = m;
        s.velocity_window_s = ab_n * 1e-3;
        s.kill_primary_at_s = std::numeric_limits<double>::quiet_NaN();
        s.dir = spec.dir / (m == 1 ? "ab-M1" : "ab-M2");
        s.label = m == 1 ? "ab M=1" : "ab M=2";
        s.monitor = false;
        std::filesystem::create_directories(s.dir);
        (m == 1 ? ab1 : ab2) = std::make_unique<DistributedResult>(RunOne(s, designs));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    SetExitCode(1);
    return;
  }
  // Fig. 3's fault-free curve and the fault-free variances: the in-process simulation with the
  // same seed (fast; the distributed run's own statistics are in the table).
  pd::ScenarioConfig h = cfg;
  h.plant.faults = pd::PendulumFaults{};
  const pd::ScenarioResult healthy = faults.kind() == pd::FaultKind::kNone ? d.result : pd::RunScenario(h, designs);
  ReportExtras x;
  x.mode = std::string("distributed ") + (a.realtime ? "real time" : "lockstep") +
           ": derivlab-plant, derivlab-estimator x" + (spec.backup ? "2" : "1") +
           ", derivlab-diagnosis, derivlab-controller as processes over DDS domain " + std::to_string(spec.domain);
  x.header = "derivlab scenario (seed " + std::to_string(a.seed) + "): " + x.mode;
  x.healthy_label = faults.kind() == pd::FaultKind::kNone ? "this run"
                                                          : "in-process fault-free companion run, same seed";
  x.ab_tap = false;
  x.ok = d.failed_service.empty() && (!ab1 || ab1->failed_service.empty()) && (!ab2 || ab2->failed_service.empty());
  x.extra["services"] = ServicesJson(d);
  x.extra["wall_s"] = d.wall_s;
  x.extra["plant_steps"] = d.steps;
  x.extra["domain"] = spec.domain;
  x.extra["fault_report_received"] = d.have_report;
  if (!d.failed_service.empty()) x.extra["failed_service"] = d.failed_service;
  if (!d.have_report) x.extra["fault_detected"] = "no report";
  std::ostringstream t;
  t << "processes (logs and configs in " << spec.dir.string() << "):\n";
  for (const auto& s : d.services) t << "  " << s.description << "\n";
  t << "  " << d.steps << " plant steps in " << Fmt("%.1f", d.wall_s) << " s wall time\n";
  if (!d.failed_service.empty()) t << "FAILED: " << d.failed_service << "\n";
  if (!d.monitored.empty()) {
    t << "estimates against the ground truth (derivlab-monitor; delay = least-squares shift over the run,\n"
         "predicted by Theorem 1: T/2 for M = j, 0 for M = j + 1):\n"
         "  variant       ch   j M  T [ms]   delay meas / pred [ms]      RMSE     noise std\n";
    json mj = json::array();
    for (const auto& m : d.monitored) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "  %-12s  %-3s  %d %d  %6.1f   %8.2f / %6.2f          %9.4g  %9.4g\n", m.id.c_str(),
                    m.channel.c_str(), m.deriv, m.order, m.window_s * 1e3, m.delay_measured_s * 1e3,
                    m.delay_predicted_s * 1e3, m.rmse, m.noise_std_measured);
      t << buf;
      mj.push_back({{"id", m.id}, {"channel", m.channel}, {"deriv", m.deriv}, {"order", m.order},
                    {"window_s", m.window_s}, {"delay_measured_s", m.delay_measured_s},
                    {"delay_predicted_s", m.delay_predicted_s}, {"rmse", m.rmse},
                    {"noise_std_measured", m.noise_std_measured}, {"received", m.received}});
    }
    x.extra["monitor"] = mj;
  } else if (!d.monitor_note.empty()) {
    t << d.monitor_note << "\n";
  }
  x.text = t.str();
  Report(a, faults, designs, d.result, healthy, ab1 ? &ab1->result : nullptr, ab2 ? &ab2->result : nullptr, x, dir);
  if (!d.have_report && !a.json_out) std::cout << "note: no fault report arrived from derivlab-diagnosis\n";
}

void RunScenarioCommand(const ScenarioArgs& a) {
  pd::PendulumFaults faults;
  try {
    faults = pd::PendulumFaults::Parse(a.fault);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--fault: ") + e.what());
  }
  if (!(a.ab_window_s > 0.0) || !std::isfinite(a.ab_window_s)) {
    throw UsageError("--ab-window " + Fmt("%g", a.ab_window_s) + " must be a positive number of seconds");
  }
  int ab_n = 0;
  try {
    ab_n = estimator::DesignSpec::SamplesForWindow(a.ab_window_s, 1e-3);
  } catch (const std::invalid_argument& e) {
    throw UsageError("--ab-window " + Fmt("%g", a.ab_window_s) + ": " + e.what());
  }
  if (a.in_process && a.distributed) throw UsageError("--in-process and --distributed: choose one");
  if (a.domain && (*a.domain < 0 || *a.domain > 232)) {
    throw UsageError("--domain " + std::to_string(*a.domain) + " is not a DDS domain id 0..232");
  }
  if (!std::isnan(a.kill_primary_at_s)) {
    if (a.in_process) throw UsageError("--kill-primary-at needs the distributed run (not --in-process)");
    if (!(a.kill_primary_at_s >= 0.0) || !std::isfinite(a.kill_primary_at_s)) {
      throw UsageError("--kill-primary-at " + Fmt("%g", a.kill_primary_at_s) + " is not a plant time >= 0 s");
    }
  }
  const std::filesystem::path dir(a.out);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--out " + a.out + ": cannot create the directory (" + ec.message() + ")");

  pd::LabDesigns designs;
  try {
    designs = pd::DesignLab(pd::PendulumParams{});
  } catch (const pd::DesignError& e) {
    std::fprintf(stderr, "error: trajectory design: %s\n", e.what());
    SetExitCode(1);
    return;
  }
  pd::ScenarioConfig cfg = pd::ScenarioConfig::Default();
  cfg.plant.faults = faults;
  cfg.plant.sensors.seed = a.seed;
  cfg.controller.compensate = !a.no_compensation;
  if (!a.in_process) {
    RunDistributed(a, faults, designs, cfg, ab_n, dir);
    return;
  }
  if (a.realtime) {
    auto start = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
    const double t0 = cfg.plant.initial.t_s;
    cfg.on_step = [start, t0](double t) {
      std::this_thread::sleep_until(*start + std::chrono::duration<double>(t - t0));
    };
  }
  const pd::ScenarioResult r = pd::RunScenario(cfg, designs);
  std::unique_ptr<pd::ScenarioResult> healthy;
  {
    pd::ScenarioConfig h = cfg;
    h.plant.faults = pd::PendulumFaults{};
    h.on_step = nullptr;
    healthy = std::make_unique<pd::ScenarioResult>(
        faults.kind() == pd::FaultKind::kNone ? r : pd::RunScenario(h, designs));
  }
  // A/B: the same stabilisation (tap on the pole 1 s after the LQR starts), velocities from the
  // M = j = 1 and the M = j + 1 = 2 variant of the same window.
  std::unique_ptr<pd::ScenarioResult> ab_m1, ab_m2;
  if (a.ab) {
    pd::ScenarioConfig c = cfg;
    c.on_step = nullptr;
    c.kick_at_s = designs.swing_up.end_s() + 1.0;
    c.kick_omega_rad_s = a.ab_kick_rad_s;
    c.velocity.name = "M1";
    c.velocity.stream = estimator::StreamConfig{1, ab_n, 1e-3, estimator::EvalPoint::End()};
    ab_m1 = std::make_unique<pd::ScenarioResult>(pd::RunScenario(c, designs));
    c.velocity.name = "M2";
    c.velocity.stream = estimator::StreamConfig{2, ab_n, 1e-3, estimator::EvalPoint::End()};
    ab_m2 = std::make_unique<pd::ScenarioResult>(pd::RunScenario(c, designs));
  }

  ReportExtras x;
  x.mode = "in-process lockstep";
  x.header = "derivlab scenario: inverted pendulum lab, in-process lockstep simulation (seed " + std::to_string(a.seed) + ")";
  x.healthy_label = faults.kind() == pd::FaultKind::kNone ? "this run" : "fault-free companion run, same seed";
  x.ab_tap = true;
  Report(a, faults, designs, r, *healthy, ab_m1.get(), ab_m2.get(), x, dir);
}

void Report(const ScenarioArgs& a, const pd::PendulumFaults& faults, const pd::LabDesigns& designs,
            const pd::ScenarioResult& r, const pd::ScenarioResult& healthy_run, const pd::ScenarioResult* ab_m1,
            const pd::ScenarioResult* ab_m2, const ReportExtras& x, const std::filesystem::path& dir) {
  const pd::ScenarioResult* healthy = &healthy_run;
  const bool png = !a.no_plot && plot::GnuplotAvailable();
  std::vector<std::string> files;
  std::string plot_note;
  try {
    files = WriteFigures(dir, r, faults.kind() == pd::FaultKind::kNone ? nullptr : healthy, png);
    if (!png) plot_note = a.no_plot ? "plots skipped (--no-plot)" : "gnuplot not available: CSV only";
  } catch (const std::exception& e) {
    plot_note = std::string("plots failed: ") + e.what();
  }
  if (ab_m1 && png) {
    try {
      plot::Figure fig{"A/B: LQR velocities from M = 1 vs M = 2, window " + Fmt("%g", a.ab_window_s) + " s", {}, 1200, 380};
      plot::Panel p{x.ab_tap ? "pole angle after a tap at t = " + Fmt("%.1f", designs.swing_up.end_s() + 1.0) + " s" :
                               "pole angle after the swing-up (" + x.mode + ")",
                    "t [s]", "phi [rad]", {}};
      std::vector<double> t1, p1, p2;
      for (std::size_t i = 0; i < ab_m1->t_s.size(); i += 5) {
        if (ab_m1->t_s[i] < designs.swing_up.end_s()) continue;
        t1.push_back(ab_m1->t_s[i]);
        p1.push_back(pd::WrapAngle(ab_m1->phi_true[i]));
        p2.push_back(i < ab_m2->phi_true.size() ? pd::WrapAngle(ab_m2->phi_true[i]) : NAN);
      }
      p.series.push_back({"M = j = 1 (late by T/2)", t1, p1, false});
      p.series.push_back({"M = j + 1 = 2 (no delay)", t1, p2, false});
      fig.panels = {p};
      plot::WritePng(dir / "ab_velocity_order.png", fig);
      files.push_back((dir / "ab_velocity_order.png").string());
    } catch (const std::exception& e) {
      plot_note += std::string(" A/B plot failed: ") + e.what();
    }
  }

  const pd::FaultReport& rep = r.report;
  const bool detected_any = r.report_received || rep.valid;
  json j;
  j["mode"] = x.mode;
  j["seed"] = a.seed;
  j["fault_injected"] = a.fault;
  j["compensation"] = !a.no_compensation;
  j["fault_detected"] = rep.valid ? pd::ToString(rep.kind) : "undecided";
  if (rep.valid && rep.kind != pd::FaultKind::kNone) j["fault_estimate"] = rep.estimate;
  if (faults.kind() != pd::FaultKind::kNone) j["fault_true"] = TrueSize(faults);
  j["fa_hat_eq43_as_printed"] = rep.fa_hat_paper;
  j["decision_t_s"] = rep.decided_at_s;
  j["decision_reason"] = rep.reason;
  j["report_received"] = r.report_received;
  j["success"] = r.success;
  j["outcome"] = r.outcome;
  j["final_angle_rad"] = r.final_angle_rad;
  j["max_abs_angle_last_2s_rad"] = Finite(r.max_abs_angle_last_s_rad);
  j["cart_range_m"] = {r.cart_min_m, r.cart_max_m};
  j["rail_hit"] = r.rail_hit;
  j["residuals"] = {{"r1", StatsJson(rep.r1)}, {"r2", StatsJson(rep.r2)},
                    {"x_dev", StatsJson(rep.ex)}, {"phi_dev", StatsJson(rep.ephi)}};
  j["fault_free_variance"] = {
      {"r1", {{"predicted", healthy->report.r1.predicted_var}, {"measured", healthy->report.r1.var}}},
      {"r2", {{"predicted", healthy->report.r2.predicted_var}, {"measured", healthy->report.r2.var}}},
      {"x_dev", {{"predicted", healthy->report.ex.predicted_var}, {"measured", healthy->report.ex.var}}}};
  j["designs"] = {r.side_step_summary, r.swing_up_summary};
  j["events"] = r.events;
  j["files"] = files;
  if (!plot_note.empty()) j["plot_note"] = plot_note;
  if (ab_m1) {
    auto abj = [](const pd::ScenarioResult& s) {
      return json{{"success", s.success},
                  {"outcome", s.outcome},
                  {"max_abs_angle_after_lqr_rad", s.max_abs_angle_stabilise_rad},
                  {"rms_angle_last_2s_rad", Finite(s.rms_angle_last_s_rad)},
                  {"recovery_after_tap_s", std::isfinite(s.kick_recovery_s) ? json(s.kick_recovery_s) : json(nullptr)},
                  {"settle_time_after_lqr_start_s", Finite(s.settle_time_s)},
                  {"rms_cart_m", s.rms_cart_stabilise_m}};
    };
    j["ab"] = {{"window_s", a.ab_window_s}, {"tap_rad_s", x.ab_tap ? json(a.ab_kick_rad_s) : json(nullptr)},
               {"M_j", abj(*ab_m1)}, {"M_j_plus_1", abj(*ab_m2)}};
  }
  for (const auto& [k, v] : x.extra.items()) j[k] = v;
  {
    std::ofstream f(dir / "report.json");
    f << j.dump(2) << "\n";
  }

  std::ostringstream o;
  o << x.header << "\n";
  o << "fault injected: " << FaultText(faults) << "; compensation " << (a.no_compensation ? "OFF" : "on") << "\n";
  o << "trajectory designs (BVP of eq. 37 by shooting):\n  " << r.side_step_summary << "\n  "
    << r.swing_up_summary << "\n";
  o << "diagnosis at t = " << Fmt("%.3f", rep.decided_at_s) << " s (residuals over [" << r.diagnosis.t_begin_s
    << ", " << r.diagnosis.t_end_s << "] s, T = " << r.diagnosis.window_s << " s, M = " << r.diagnosis.order
    << "; phi'' shifted back by T/2):\n";
  o << "  statistic              measured    predicted    threshold   deviates\n";
  auto mean_line = [&](const char* l, const pd::ResidualStats& s) {
    o << StatsLine(l, s.mean, s.predicted_mean, s.mean_threshold, s.mean_deviates, "(|mean - predicted| > threshold)");
  };
  auto var_line = [&](const char* l, const pd::ResidualStats& s) {
    o << StatsLine(l, s.var, s.predicted_var, s.var_threshold, s.var_deviates,
                   ("(predicted = signal " + Fmt("%.2e", s.predicted_signal_var) + " + noise " +
                    Fmt("%.2e", s.predicted_noise_var) + ")").c_str());
  };
  mean_line("r1 mean [m/s]", rep.r1);
  var_line("r1 var", rep.r1);
  mean_line("r2 mean", rep.r2);
  var_line("r2 var", rep.r2);
  mean_line("x_m-x* mean [m]", rep.ex);
  mean_line("phi_m-phi* mean", rep.ephi);
  o << "  thresholds: variance " << r.diagnosis.var_multiple << " x predicted; mean " << r.diagnosis.mean_multiple
    << " x predicted std of the mean + " << r.diagnosis.mean_floor_fraction << " x predicted std of the residual\n";
  o << "  fault-free variances, predicted vs measured (" << x.healthy_label << "):\n"
    << "    var r1: predicted " << Fmt("%.3e", healthy->report.r1.predicted_var) << "  measured " << Fmt("%.3e", healthy->report.r1.var) << "\n"
    << "    var r2: predicted " << Fmt("%.3e", healthy->report.r2.predicted_var) << "  measured " << Fmt("%.3e", healthy->report.r2.var)
    << "   (paper: 6.4e-4 fault-free, 0.024 at 20 % actuator loss, threshold 0.001)\n"
    << "    var x_m-x*: predicted " << Fmt("%.3e", healthy->report.ex.predicted_var) << "  measured " << Fmt("%.3e", healthy->report.ex.var) << "\n";
  o << "  decision: " << (rep.valid ? pd::ToString(rep.kind) : "none possible");
  if (rep.valid && rep.kind != pd::FaultKind::kNone) {
    o << ", estimate " << Fmt("%.5g", rep.estimate);
    if (faults.kind() == rep.kind) {
      const double truth = TrueSize(faults);
      const double ref = rep.kind == pd::FaultKind::kActuator ? std::abs(1.0 - truth) : std::abs(truth);
      o << " (true " << Fmt("%.5g", truth) << ", error " << Fmt("%.1f", 100.0 * std::abs(rep.estimate - truth) / ref)
        << " % of the fault)";
    }
    if (rep.kind == pd::FaultKind::kActuator) o << "; eq. (43) as printed gives " << Fmt("%.5g", rep.fa_hat_paper);
  }
  o << "\n  why: " << rep.reason << "\n";
  if (!detected_any) o << "  (no report)\n";
  o << "outcome: " << (r.success ? "SUCCESS" : "FAILURE") << " (" << r.outcome << ")\n";
  o << "  final angle " << Fmt("%.4f", r.final_angle_rad) << " rad, max |phi| over the last 2 s "
    << (std::isnan(r.max_abs_angle_last_s_rad) ? std::string("n/a (the run ended before them)")
                                                : Fmt("%.4f", r.max_abs_angle_last_s_rad) + " rad")
    << ", cart range [" << Fmt("%.3f", r.cart_min_m) << ", "
    << Fmt("%.3f", r.cart_max_m) << "] m (rail +-0.8 m)\n";
  o << "events:\n";
  for (const auto& e : r.events) o << "  " << e << "\n";
  if (ab_m1) {
    o << "A/B closed loop, LQR velocities from a window of " << a.ab_window_s << " s";
    if (x.ab_tap) o << ", tap of " << a.ab_kick_rad_s << " rad/s on the pole 1 s after the LQR starts";
    o << (x.ab_tap ? "" : " (" + x.mode + ")") << ":\n";
    o << "  variant          outcome   max|phi| after LQR   rms phi last 2 s   "
      << (x.ab_tap ? "recovery(|phi|<0.01)" : "settled(|phi|<0.05)") << "   rms cart\n";
    for (auto [name, s] : {std::pair{"M = j = 1  ", ab_m1}, {"M = j+1 = 2", ab_m2}}) {
      char buf[256];
      const double t_rec = x.ab_tap ? s->kick_recovery_s : s->settle_time_s;
      std::snprintf(buf, sizeof buf, "  %s      %-8s  %10.4f rad       %10.5f rad     %8s s          %.4f m\n", name,
                    s->success ? "success" : "FAILURE", s->max_abs_angle_stabilise_rad, s->rms_angle_last_s_rad,
                    std::isfinite(t_rec) ? Fmt("%.3f", t_rec).c_str() : "never", s->rms_cart_stabilise_m);
      o << buf;
    }
    o << "  (" << ab_m1->outcome << " / " << ab_m2->outcome << ")\n";
  }
  o << x.text;
  o << "files:";
  for (const auto& f : files) o << " " << f;
  o << " " << (dir / "report.json").string() << "\n";
  if (!plot_note.empty()) o << "note: " << plot_note << "\n";
  {
    std::ofstream f(dir / "report.txt");
    f << o.str();
  }
  if (a.json_out) {
    std::cout << j.dump() << "\n";
  } else {
    std::cout << o.str();
  }
  SetExitCode(r.success && x.ok ? 0 : 1);
}

const bool kRegistered = RegisterCommand("scenario", [](CLI::App& app) {
  auto args = std::make_shared<ScenarioArgs>();
  auto* sub = app.add_subcommand(
      "scenario",
      "inverted pendulum lab (Section V-B): diagnostic side-step, fault isolation, compensated "
      "swing-up and LQR stabilisation, every part a process over DDS (or --in-process); exit 1 when "
      "the swing-up/stabilisation or a process fails");
  sub->add_option("--fault", args->fault, "none | actuator:F | x-offset:M | phi-offset:RAD")
      ->capture_default_str();
  sub->add_flag("--no-compensation", args->no_compensation, "diagnose but do not compensate");
  sub->add_option("--seed", args->seed, "sensor noise seed")->capture_default_str();
  sub->add_option("--out", args->out, "output directory (report, CSV, PNG)")->capture_default_str();
  sub->add_flag("--json", args->json_out, "print one JSON object instead of the text report");
  sub->add_flag("--realtime", args->realtime, "the plant at the lab's real time (REALTIME pacing, 1 ms steps) "
                "instead of lockstep");
  sub->add_flag("--ab", args->ab, "also run the M = j vs M = j+1 velocity-feedback A/B");
  sub->add_option("--ab-window", args->ab_window_s, "window T (s) of the A/B velocity variants")
      ->capture_default_str();
  sub->add_option("--ab-tap", args->ab_kick_rad_s,
                  "tap on the pole in the A/B run (rad/s; --in-process only: the plant process has no tap input)")
      ->capture_default_str();
  sub->add_flag("--no-plot", args->no_plot, "write CSV only");
  sub->add_flag("--distributed", args->distributed,
                "(the default) plant, estimators, diagnosis and controller as processes over DDS");
  sub->add_flag("--in-process", args->in_process,
                "run the whole lab in this process (the plain libraries, no DDS; fast, same report)");
  sub->add_option("--domain", args->domain, "DDS domain of the processes (default: $DERIVLAB_DOMAIN or 0)");
  sub->add_option("--kill-primary-at", args->kill_primary_at_s,
                  "SIGKILL the primary estimator process at this plant time (s from 0): the controller "
                  "must switch to the backup (or stop safely with --no-backup)");
  sub->add_flag("--no-backup", args->no_backup, "no backup velocity variants (no second estimator process)");
  sub->add_flag("--no-monitor", args->no_monitor, "do not run derivlab-monitor (the estimates' delay/noise table)");
  sub->callback([args] { RunScenarioCommand(*args); });
});

}  // namespace
}  // namespace derivlab::cli

// `derivlab scenario`: the inverted pendulum lab of Section V-B (issue 4): diagnostic side-step,
// fault isolation and sizing, compensated swing-up and LQR stabilisation, with a report,
// Fig. 3/4/5-style plots and an optional M = j vs M = j+1 closed-loop A/B run.
//
// This runs the in-process lockstep simulation (derivlab::pendulum::RunScenario): plant,
// streaming estimators, diagnosis and controller in one process, deterministic per seed.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_scenario_dds.h"
#include "command.h"
#include "derivlab/launch/launcher.h"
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
  bool distributed = false;
};

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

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
      plot::Panel a{"pole angle (from upright)", "t [s]", "phi [rad]", {}};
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

/// The loopback profile unless the user chose one (hard rule: loopback only).
void EnsureLoopbackDds() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri != nullptr && *uri != '\0') return;
  for (std::filesystem::path d = launch::SelfDir(); !d.empty(); d = d.parent_path()) {
    const auto p = d / "deploy/cyclonedds/loopback.xml";
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) {
      setenv("CYCLONEDDS_URI", ("file://" + p.string()).c_str(), 1);
      return;
    }
    if (d == d.root_path()) break;
  }
#ifdef DERIVLAB_DEFAULT_DDS_URI
  setenv("CYCLONEDDS_URI", DERIVLAB_DEFAULT_DDS_URI, 1);
#endif
}

const char* KindName(int kind) {
  switch (kind) {
    case derivlab_msg_FAULT_ACTUATOR: return "actuator";
    case derivlab_msg_FAULT_X_OFFSET: return "x-offset";
    case derivlab_msg_FAULT_PHI_OFFSET: return "phi-offset";
    default: return "none";
  }
}

void RunDistributedCommand(const ScenarioArgs& a, const pd::PendulumFaults& faults,
                           const std::filesystem::path& dir) {
  EnsureLoopbackDds();
  DistributedResult d;
  try {
    d = RunDistributedScenario(faults, a.seed, !a.no_compensation, dir, launch::SelfDir());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    SetExitCode(1);
    return;
  }
  const bool success = d.completed && !d.rail_hit && d.max_abs_phi_last_2s < 0.05 && d.controller_exit == 0;
  std::string outcome = success ? "success" :
                        !d.failure.empty() ? "failure: " + d.failure :
                        !d.completed ? "failure: the controller did not finish (see controller.log)" :
                        d.controller_exit != 0 ? "failure: the controller ended in hold/safe stop (see controller.log)" :
                        "failure: |phi| reached " + Fmt("%.4f", d.max_abs_phi_last_2s) + " rad in the last 2 s";
  std::vector<std::string> files;
  std::string plot_note;
  try {
    plot::WriteCsv(dir / "fig5_trajectory.csv", {"t_s", "phi_true_rad", "x_true_m", "x_meas_m", "u_cmd_m_s"},
                   {&d.t_s, &d.phi_true, &d.x_true, &d.x_meas, &d.u_cmd});
    files.push_back((dir / "fig5_trajectory.csv").string());
    if (!a.no_plot && plot::GnuplotAvailable()) {
      plot::Figure fig{"Fig. 5 (distributed run): side-step, swing-up and stabilisation", {}, 1200, 380};
      plot::Panel ap{"pole angle (from upright)", "t [s]", "phi [rad]", {}};
      ap.series.push_back({"phi (true)", Thin(d.t_s, 5), Thin(d.phi_true, 5), false});
      plot::Panel xp{"cart position", "t [s]", "x [m]", {}};
      xp.series.push_back({"x (true)", Thin(d.t_s, 5), Thin(d.x_true, 5), false});
      fig.panels = {ap, xp};
      plot::WritePng(dir / "fig5_trajectory.png", fig);
      files.push_back((dir / "fig5_trajectory.png").string());
    }
  } catch (const std::exception& e) {
    plot_note = std::string("plots failed: ") + e.what();
  }
  json j;
  j["mode"] = "distributed lockstep: derivlab-diagnosis and derivlab-controller processes over DDS; "
              "plant and estimator bank inside derivlab scenario";
  j["seed"] = a.seed;
  j["fault_injected"] = a.fault;
  j["compensation"] = !a.no_compensation;
  j["fault_detected"] = d.have_report ? KindName(d.kind) : "no report";
  if (d.have_report && d.kind != derivlab_msg_FAULT_NONE) j["fault_estimate"] = d.estimate;
  j["success"] = success;
  j["outcome"] = outcome;
  j["final_angle_rad"] = d.final_angle_rad;
  j["max_abs_angle_last_2s_rad"] = d.max_abs_phi_last_2s;
  j["cart_range_m"] = {d.cart_min_m, d.cart_max_m};
  j["rail_hit"] = d.rail_hit;
  j["decision_t_s"] = d.decision_t_s;
  j["residuals"] = {{"r1", {{"mean", d.r1_mean}, {"var", d.r1_var}, {"predicted_var", d.r1_var_predicted}}},
                    {"r2", {{"mean", d.r2_mean}, {"var", d.r2_var}, {"predicted_var", d.r2_var_predicted}}},
                    {"x_dev", {{"mean", d.xdev_mean}, {"var", d.xdev_var}, {"predicted_var", d.xdev_var_predicted}}}};
  j["service_exit_codes"] = {{"diagnosis", d.diagnosis_exit}, {"controller", d.controller_exit}};
  j["files"] = files;
  if (!plot_note.empty()) j["plot_note"] = plot_note;
  std::ofstream(dir / "report.json") << j.dump(2) << "\n";
  std::ostringstream o;
  o << "derivlab scenario --distributed (seed " << a.seed << "): derivlab-diagnosis and derivlab-controller as\n"
    << "separate processes over DDS in lockstep; the plant and the estimator bank run inside this process\n";
  o << "fault injected: " << FaultText(faults) << "; compensation " << (a.no_compensation ? "OFF" : "on") << "\n";
  if (d.have_report) {
    o << "fault report (t = " << Fmt("%.3f", d.decision_t_s) << " s): " << KindName(d.kind);
    if (d.kind != derivlab_msg_FAULT_NONE) o << ", estimate " << Fmt("%.5g", d.estimate);
    o << "\n  var r1 " << Fmt("%.3e", d.r1_var) << " (fault-free predicted " << Fmt("%.3e", d.r1_var_predicted)
      << "), var r2 " << Fmt("%.3e", d.r2_var) << " (predicted " << Fmt("%.3e", d.r2_var_predicted)
      << "), mean x_m-x* " << Fmt("%.3e", d.xdev_mean) << " m\n";
  } else {
    o << "no fault report arrived\n";
  }
  o << "outcome: " << (success ? "SUCCESS" : "FAILURE") << " (" << outcome << ")\n";
  o << "  final angle " << Fmt("%.4f", d.final_angle_rad) << " rad, max |phi| over the last 2 s "
    << Fmt("%.4f", d.max_abs_phi_last_2s) << " rad, cart range [" << Fmt("%.3f", d.cart_min_m) << ", "
    << Fmt("%.3f", d.cart_max_m) << "] m; service exit codes: diagnosis " << d.diagnosis_exit << ", controller "
    << d.controller_exit << "\n";
  o << "logs and configs: " << dir.string() << "/{diagnosis,controller}.{log,textproto}\n";
  std::ofstream(dir / "report.txt") << o.str();
  if (a.json_out) std::cout << j.dump() << "\n";
  else std::cout << o.str();
  SetExitCode(success ? 0 : 1);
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
    ab_n = DesignSpec::SamplesForWindow(a.ab_window_s, 1e-3);
  } catch (const std::invalid_argument& e) {
    throw UsageError("--ab-window " + Fmt("%g", a.ab_window_s) + ": " + e.what());
  }
  const std::filesystem::path dir(a.out);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--out " + a.out + ": cannot create the directory (" + ec.message() + ")");

  if (a.distributed) {
    RunDistributedCommand(a, faults, dir);
    return;
  }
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
    c.velocity.stream = StreamConfig{1, ab_n, 1e-3, EvalPoint::End()};
    ab_m1 = std::make_unique<pd::ScenarioResult>(pd::RunScenario(c, designs));
    c.velocity.name = "M2";
    c.velocity.stream = StreamConfig{2, ab_n, 1e-3, EvalPoint::End()};
    ab_m2 = std::make_unique<pd::ScenarioResult>(pd::RunScenario(c, designs));
  }

  const bool png = !a.no_plot && plot::GnuplotAvailable();
  std::vector<std::string> files;
  std::string plot_note;
  try {
    files = WriteFigures(dir, r, faults.kind() == pd::FaultKind::kNone ? nullptr : healthy.get(), png);
    if (!png) plot_note = a.no_plot ? "plots skipped (--no-plot)" : "gnuplot not available: CSV only";
  } catch (const std::exception& e) {
    plot_note = std::string("plots failed: ") + e.what();
  }
  if (ab_m1 && png) {
    try {
      plot::Figure fig{"A/B: LQR velocities from M = 1 vs M = 2, window " + Fmt("%g", a.ab_window_s) + " s", {}, 1200, 380};
      plot::Panel p{"pole angle after a tap at t = " + Fmt("%.1f", designs.swing_up.end_s() + 1.0) + " s", "t [s]", "phi [rad]", {}};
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
  j["mode"] = "in-process lockstep";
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
  j["max_abs_angle_last_2s_rad"] = r.max_abs_angle_last_s_rad;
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
                  {"rms_angle_last_2s_rad", s.rms_angle_last_s_rad},
                  {"recovery_after_tap_s", std::isfinite(s.kick_recovery_s) ? json(s.kick_recovery_s) : json(nullptr)},
                  {"rms_cart_m", s.rms_cart_stabilise_m}};
    };
    j["ab"] = {{"window_s", a.ab_window_s}, {"tap_rad_s", a.ab_kick_rad_s},
               {"M_j", abj(*ab_m1)}, {"M_j_plus_1", abj(*ab_m2)}};
  }
  {
    std::ofstream f(dir / "report.json");
    f << j.dump(2) << "\n";
  }

  std::ostringstream o;
  o << "derivlab scenario: inverted pendulum lab, in-process lockstep simulation (seed " << a.seed << ")\n";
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
  o << "  fault-free variances, predicted vs measured (" << (faults.kind() == pd::FaultKind::kNone ? "this run" : "fault-free companion run, same seed") << "):\n"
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
    << Fmt("%.4f", r.max_abs_angle_last_s_rad) << " rad, cart range [" << Fmt("%.3f", r.cart_min_m) << ", "
    << Fmt("%.3f", r.cart_max_m) << "] m (rail +-0.8 m)\n";
  o << "events:\n";
  for (const auto& e : r.events) o << "  " << e << "\n";
  if (ab_m1) {
    o << "A/B closed loop, LQR velocities from a window of " << a.ab_window_s << " s, tap of "
      << a.ab_kick_rad_s << " rad/s on the pole 1 s after the LQR starts:\n";
    o << "  variant          outcome   max|phi| after LQR   rms phi last 2 s   recovery(|phi|<0.01)   rms cart\n";
    for (auto [name, s] : {std::pair{"M = j = 1  ", ab_m1.get()}, {"M = j+1 = 2", ab_m2.get()}}) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "  %s      %-8s  %10.4f rad       %10.5f rad     %8s s          %.4f m\n", name,
                    s->success ? "success" : "FAILURE", s->max_abs_angle_stabilise_rad, s->rms_angle_last_s_rad,
                    std::isfinite(s->kick_recovery_s) ? Fmt("%.3f", s->kick_recovery_s).c_str() : "never",
                    s->rms_cart_stabilise_m);
      o << buf;
    }
    o << "  (" << ab_m1->outcome << " / " << ab_m2->outcome << ")\n";
  }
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
  SetExitCode(r.success ? 0 : 1);
}

const bool kRegistered = RegisterCommand("scenario", [](CLI::App& app) {
  auto args = std::make_shared<ScenarioArgs>();
  auto* sub = app.add_subcommand(
      "scenario",
      "inverted pendulum lab (Section V-B): diagnostic side-step, fault isolation, compensated "
      "swing-up and LQR stabilisation; exit 1 when the swing-up/stabilisation fails");
  sub->add_option("--fault", args->fault, "none | actuator:F | x-offset:M | phi-offset:RAD")
      ->capture_default_str();
  sub->add_flag("--no-compensation", args->no_compensation, "diagnose but do not compensate");
  sub->add_option("--seed", args->seed, "sensor noise seed")->capture_default_str();
  sub->add_option("--out", args->out, "output directory (report, CSV, PNG)")->capture_default_str();
  sub->add_flag("--json", args->json_out, "print one JSON object instead of the text report");
  sub->add_flag("--realtime", args->realtime, "pace the simulation at the lab's real time (1 ms steps)");
  sub->add_flag("--ab", args->ab, "also run the M = j vs M = j+1 velocity-feedback A/B");
  sub->add_option("--ab-window", args->ab_window_s, "window T (s) of the A/B velocity variants")
      ->capture_default_str();
  sub->add_option("--ab-tap", args->ab_kick_rad_s, "tap on the pole in the A/B run (rad/s)")
      ->capture_default_str();
  sub->add_flag("--no-plot", args->no_plot, "write CSV only");
  sub->add_flag("--distributed", args->distributed,
                "run derivlab-diagnosis and derivlab-controller as processes over DDS (lockstep); "
                "the plant and estimators stay in this process");
  sub->callback([args] { RunScenarioCommand(*args); });
});

}  // namespace
}  // namespace derivlab::cli

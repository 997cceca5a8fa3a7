#include "derivlab/lab/scenario_report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "derivlab/plot/plot.h"
#include "derivlab/version.h"

namespace derivlab::lab {
namespace {

namespace pd = derivlab::pendulum;
using nlohmann::json;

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

json ServicesJson(const std::vector<ServiceOutcome>& services) {
  json s = json::object();
  for (const auto& o : services) {
    s[o.name] = {{"exit_code", o.exit_code}, {"signal", o.term_signal}, {"failed", o.failed}, {"how", o.description}};
  }
  return s;
}

json MonitorJson(const std::vector<MonitoredVariant>& monitor) {
  json mj = json::array();
  for (const auto& m : monitor) {
    mj.push_back({{"id", m.id}, {"channel", m.channel}, {"deriv", m.deriv}, {"order", m.order},
                  {"window_s", m.window_s}, {"delay_measured_s", m.delay_measured_s},
                  {"delay_predicted_s", m.delay_predicted_s}, {"rmse", m.rmse},
                  {"noise_std_measured", m.noise_std_measured}, {"received", m.received}});
  }
  return mj;
}

json TimingJson(const std::vector<monitor::TimingFigures>& timing) {
  json tj = json::object();
  for (const auto& t : timing) {
    json q = {{"unit", t.unit},         {"count", t.count},       {"p50", Finite(t.p50)}, {"p90", Finite(t.p90)},
              {"p99", Finite(t.p99)},   {"p99_9", Finite(t.p999)}, {"max", Finite(t.max)}};
    if (t.steps.total() > 0) {
      q["steps_own"] = t.steps.own;
      q["steps_planned"] = t.steps.planned;
      q["steps_held"] = t.steps.held;
      q["steps_zero"] = t.steps.zero;
    }
    tj[t.source][t.quantity] = q;
  }
  return tj;
}

/// Every `step`-th point of a trace (plots of 9000 points per curve are slow for gnuplot).
std::vector<double> Thin(const std::vector<double>& v, std::size_t step) {
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); i += step) out.push_back(v[i]);
  return out;
}

std::string StatsLine(const std::string& label, double measured, double predicted, double threshold,
                      bool dev, const std::string& extra) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %-18s %12.4e %12.4e %12.4e   %-3s %s\n", label.c_str(), measured, predicted,
                threshold, dev ? "YES" : "no", extra.c_str());
  return buf;
}

AbLoopFigures AbLoop(std::string key, std::string label, const pd::ScenarioResult& s) {
  AbLoopFigures l;
  l.key = std::move(key);
  l.label = std::move(label);
  l.success = s.success;
  l.outcome = s.outcome;
  l.max_abs_angle_after_lqr_rad = s.max_abs_angle_stabilise_rad;
  l.rms_angle_last_2s_rad = s.rms_angle_last_s_rad;
  l.recovery_after_tap_s = s.kick_recovery_s;
  l.settle_time_after_lqr_start_s = s.settle_time_s;
  l.rms_cart_m = s.rms_cart_stabilise_m;
  return l;
}

ProcessesFigures Processes(const ProcessRuns& p) {
  const DistributedResult& d = *p.run;
  ProcessesFigures f;
  f.dir = p.dir.string();
  f.services = d.services;
  f.wall_s = d.wall_s;
  f.plant_steps = d.steps;
  f.domain = p.domain;
  f.fault_report_received = d.have_report;
  f.failed_service = d.failed_service;
  f.monitor = d.monitored;
  f.monitor_note = d.monitor_note;
  if (p.realtime) f.timing = d.timing;
  return f;
}

/// The A/B plot: the pole angle of both loops after the swing-up.
void WriteAbFigure(const std::filesystem::path& dir, const ScenarioReportInputs& in, const ScenarioReport& rep) {
  const pd::ScenarioResult& m1 = *in.ab_m_j;
  const pd::ScenarioResult& m2 = *in.ab_m_j_plus_1;
  plot::Figure fig{"A/B: LQR velocities from M = 1 vs M = 2, window " + Fmt("%g", in.ab_window_s) + " s", {}, 1200, 380};
  plot::Panel p{rep.ab->tap_rad_s ? "pole angle after a tap at t = " + Fmt("%.1f", in.swing_up_end_s + 1.0) + " s"
                                  : "pole angle after the swing-up (" + rep.mode + ")",
                "t [s]", "phi [rad]", {}};
  std::vector<double> t1, p1, p2;
  for (std::size_t i = 0; i < m1.t_s.size(); i += 5) {
    if (m1.t_s[i] < in.swing_up_end_s) continue;
    t1.push_back(m1.t_s[i]);
    p1.push_back(pd::WrapAngle(m1.phi_true[i]));
    p2.push_back(i < m2.phi_true.size() ? pd::WrapAngle(m2.phi_true[i]) : NAN);
  }
  p.series.push_back({"M = j = 1 (late by T/2)", t1, p1, false});
  p.series.push_back({"M = j + 1 = 2 (no delay)", t1, p2, false});
  fig.panels = {p};
  plot::WritePng(dir / "ab_velocity_order.png", fig);
}

}  // namespace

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

ScenarioReport ScenarioReport::From(const ScenarioReportInputs& in) {
  if (in.run == nullptr) throw std::invalid_argument("scenario report: run is missing");
  if (in.fault_free == nullptr) throw std::invalid_argument("scenario report: fault_free is missing");
  if ((in.ab_m_j == nullptr) != (in.ab_m_j_plus_1 == nullptr)) {
    throw std::invalid_argument("scenario report: ab_m_j and ab_m_j_plus_1 must be given together");
  }
  if (in.processes && in.processes->run == nullptr) {
    throw std::invalid_argument("scenario report: processes.run is missing");
  }
  const pd::ScenarioResult& r = *in.run;
  const pd::FaultReport& h = in.fault_free->report;
  const bool faulty = in.faults.kind() != pd::FaultKind::kNone;
  ScenarioReport rep;
  if (in.processes) {
    const ProcessRuns& p = *in.processes;
    rep.mode = std::string("distributed ") + (p.realtime ? "real time" : "lockstep") +
               ": derivlab-plant, derivlab-estimator x" + (p.backup ? "2" : "1") +
               ", derivlab-diagnosis, derivlab-controller as processes over DDS domain " + std::to_string(p.domain);
    rep.header = "derivlab scenario (seed " + std::to_string(in.seed) + "): " + rep.mode;
    rep.fault_free_label = faulty ? "in-process fault-free companion run, same seed" : "this run";
    rep.processes = Processes(p);
    for (const DistributedResult* d : {p.run, p.ab_m_j, p.ab_m_j_plus_1}) {
      if (d != nullptr && !d->failed_service.empty()) rep.processes_ok = false;
    }
  } else {
    rep.mode = "in-process lockstep";
    rep.header = "derivlab scenario: inverted pendulum lab, in-process lockstep simulation (seed " +
                 std::to_string(in.seed) + ")";
    rep.fault_free_label = faulty ? "fault-free companion run, same seed" : "this run";
  }
  rep.seed = in.seed;
  rep.fault_injected = in.fault_spec;
  rep.fault_injected_text = FaultText(in.faults);
  rep.fault_kind = in.faults.kind();
  if (faulty) rep.fault_true = TrueSize(in.faults);
  rep.compensation = in.compensation;
  rep.designs = {r.side_step_summary, r.swing_up_summary};
  rep.diagnosis = r.diagnosis;
  rep.decision = r.report;
  rep.fault_detected = rep.processes && !rep.processes->fault_report_received ? "no report"
                       : r.report.valid                                        ? pd::ToString(r.report.kind)
                                                                               : "undecided";
  rep.report_received = r.report_received;
  const std::string paper_r2 = "   (paper: 6.4e-4 fault-free, 0.024 at 20 % actuator loss, threshold 0.001)";
  using FFV = ResidualFigures::FaultFreeVariance;
  rep.residuals = {
      {"r1", "r1", " [m/s]", true, r.report.r1, FFV{h.r1.predicted_var, h.r1.var, ""}},
      {"r2", "r2", "", true, r.report.r2, FFV{h.r2.predicted_var, h.r2.var, paper_r2}},
      {"x_dev", "x_m-x*", " [m]", false, r.report.ex, FFV{h.ex.predicted_var, h.ex.var, ""}},
      {"phi_dev", "phi_m-phi*", "", false, r.report.ephi, std::nullopt}};
  rep.success = r.success;
  rep.outcome = r.outcome;
  rep.final_angle_rad = r.final_angle_rad;
  rep.max_abs_angle_last_2s_rad = r.max_abs_angle_last_s_rad;
  rep.cart_min_m = r.cart_min_m;
  rep.cart_max_m = r.cart_max_m;
  rep.rail_hit = r.rail_hit;
  rep.events = r.events;
  if (in.ab_m_j != nullptr) {
    AbFigures ab;
    ab.window_s = in.ab_window_s;
    if (!in.processes) ab.tap_rad_s = in.ab_tap_rad_s;  // the plant process has no tap input
    ab.loops = {AbLoop("M_j", "M = j = 1  ", *in.ab_m_j), AbLoop("M_j_plus_1", "M = j+1 = 2", *in.ab_m_j_plus_1)};
    rep.ab = std::move(ab);
  }
  rep.report_json = (in.dir / "report.json").string();
  return rep;
}

json ScenarioReport::ToJson() const {
  const pd::FaultReport& d = decision;
  json j;
  j["derivlab_version"] = kVersion;
  j["mode"] = mode;
  j["seed"] = seed;
  j["fault_injected"] = fault_injected;
  j["compensation"] = compensation;
  j["fault_detected"] = fault_detected;
  if (d.valid && d.kind != pd::FaultKind::kNone) j["fault_estimate"] = d.estimate;
  if (fault_true) j["fault_true"] = *fault_true;
  j["fa_hat_eq43_as_printed"] = d.fa_hat_paper;
  j["decision_t_s"] = d.decided_at_s;
  j["decision_reason"] = d.reason;
  j["report_received"] = report_received;
  j["success"] = success;
  j["outcome"] = outcome;
  j["final_angle_rad"] = final_angle_rad;
  j["max_abs_angle_last_2s_rad"] = Finite(max_abs_angle_last_2s_rad);
  j["cart_range_m"] = {cart_min_m, cart_max_m};
  j["rail_hit"] = rail_hit;
  j["residuals"] = json::object();
  j["fault_free_variance"] = json::object();
  for (const auto& res : residuals) {
    j["residuals"][res.key] = StatsJson(res.stats);
    if (res.fault_free) {
      j["fault_free_variance"][res.key] = {{"predicted", res.fault_free->predicted},
                                           {"measured", res.fault_free->measured}};
    }
  }
  j["designs"] = designs;
  j["events"] = events;
  j["files"] = files;
  if (!plot_note.empty()) j["plot_note"] = plot_note;
  if (ab) {
    j["ab"] = {{"window_s", ab->window_s}, {"tap_rad_s", ab->tap_rad_s ? json(*ab->tap_rad_s) : json(nullptr)}};
    for (const auto& l : ab->loops) {
      j["ab"][l.key] = {{"success", l.success},
                        {"outcome", l.outcome},
                        {"max_abs_angle_after_lqr_rad", l.max_abs_angle_after_lqr_rad},
                        {"rms_angle_last_2s_rad", Finite(l.rms_angle_last_2s_rad)},
                        {"recovery_after_tap_s", Finite(l.recovery_after_tap_s)},
                        {"settle_time_after_lqr_start_s", Finite(l.settle_time_after_lqr_start_s)},
                        {"rms_cart_m", l.rms_cart_m}};
    }
  }
  if (processes) {
    const ProcessesFigures& p = *processes;
    j["services"] = ServicesJson(p.services);
    j["wall_s"] = p.wall_s;
    j["plant_steps"] = p.plant_steps;
    j["domain"] = p.domain;
    j["fault_report_received"] = p.fault_report_received;
    if (!p.failed_service.empty()) j["failed_service"] = p.failed_service;
    if (!p.monitor.empty()) j["monitor"] = MonitorJson(p.monitor);
    if (!p.timing.empty()) j["timing"] = TimingJson(p.timing);
  }
  return j;
}

std::string ScenarioReport::ToText() const {
  const pd::FaultReport& d = decision;
  const pd::DiagnosisConfig& c = diagnosis;
  std::ostringstream o;
  o << header << "\n";
  o << "fault injected: " << fault_injected_text << "; compensation " << (compensation ? "on" : "OFF") << "\n";
  o << "trajectory designs (BVP of eq. 37 by shooting):\n  " << designs[0] << "\n  " << designs[1] << "\n";
  o << "diagnosis at t = " << Fmt("%.3f", d.decided_at_s) << " s (residuals over [" << c.t_begin_s << ", "
    << c.t_end_s << "] s, T = " << c.window_s << " s, M = " << c.order << "; phi'' shifted back by T/2):\n";
  o << "  statistic              measured    predicted    threshold   deviates\n";
  for (const auto& res : residuals) {
    const pd::ResidualStats& s = res.stats;
    o << StatsLine(res.label + " mean" + res.mean_unit, s.mean, s.predicted_mean, s.mean_threshold,
                   s.mean_deviates, "(|mean - predicted| > threshold)");
    if (res.var_row) {
      o << StatsLine(res.label + " var", s.var, s.predicted_var, s.var_threshold, s.var_deviates,
                     "(predicted = signal " + Fmt("%.2e", s.predicted_signal_var) + " + noise " +
                         Fmt("%.2e", s.predicted_noise_var) + ")");
    }
  }
  o << "  thresholds: variance " << c.var_multiple << " x predicted; mean " << c.mean_multiple
    << " x predicted std of the mean + " << c.mean_floor_fraction << " x predicted std of the residual\n";
  o << "  fault-free variances, predicted vs measured (" << fault_free_label << "):\n";
  for (const auto& res : residuals) {
    if (!res.fault_free) continue;
    o << "    var " << res.label << ": predicted " << Fmt("%.3e", res.fault_free->predicted) << "  measured "
      << Fmt("%.3e", res.fault_free->measured) << res.fault_free->note << "\n";
  }
  o << "  decision: " << (d.valid ? pd::ToString(d.kind) : "none possible");
  if (d.valid && d.kind != pd::FaultKind::kNone) {
    o << ", estimate " << Fmt("%.5g", d.estimate);
    if (fault_kind == d.kind && fault_true) {
      const double truth = *fault_true;
      const double ref = d.kind == pd::FaultKind::kActuator ? std::abs(1.0 - truth) : std::abs(truth);
      o << " (true " << Fmt("%.5g", truth) << ", error " << Fmt("%.1f", 100.0 * std::abs(d.estimate - truth) / ref)
        << " % of the fault)";
    }
    if (d.kind == pd::FaultKind::kActuator) o << "; eq. (43) as printed gives " << Fmt("%.5g", d.fa_hat_paper);
  }
  o << "\n  why: " << d.reason << "\n";
  if (!report_received && !d.valid) o << "  (no report)\n";
  o << "outcome: " << (success ? "SUCCESS" : "FAILURE") << " (" << outcome << ")\n";
  o << "  final angle " << Fmt("%.4f", final_angle_rad) << " rad, max |phi| over the last 2 s "
    << (std::isnan(max_abs_angle_last_2s_rad) ? std::string("n/a (the run ended before them)")
                                               : Fmt("%.4f", max_abs_angle_last_2s_rad) + " rad")
    << ", cart range [" << Fmt("%.3f", cart_min_m) << ", " << Fmt("%.3f", cart_max_m) << "] m (rail +-0.8 m)\n";
  o << "events:\n";
  for (const auto& e : events) o << "  " << e << "\n";
  if (ab) {
    const bool tap = ab->tap_rad_s.has_value();
    o << "A/B closed loop, LQR velocities from a window of " << ab->window_s << " s";
    if (tap) o << ", tap of " << *ab->tap_rad_s << " rad/s on the pole 1 s after the LQR starts";
    o << (tap ? "" : " (" + mode + ")") << ":\n";
    o << "  variant          outcome   max|phi| after LQR   rms phi last 2 s   "
      << (tap ? "recovery(|phi|<0.01)" : "settled(|phi|<0.05)") << "   rms cart\n";
    for (const auto& l : ab->loops) {
      char buf[256];
      const double t_rec = tap ? l.recovery_after_tap_s : l.settle_time_after_lqr_start_s;
      std::snprintf(buf, sizeof buf, "  %s      %-8s  %10.4f rad       %10.5f rad     %8s s          %.4f m\n",
                    l.label.c_str(), l.success ? "success" : "FAILURE", l.max_abs_angle_after_lqr_rad,
                    l.rms_angle_last_2s_rad, std::isfinite(t_rec) ? Fmt("%.3f", t_rec).c_str() : "never",
                    l.rms_cart_m);
      o << buf;
    }
    o << "  (" << ab->loops[0].outcome << " / " << ab->loops[1].outcome << ")\n";
  }
  if (processes) {
    const ProcessesFigures& p = *processes;
    o << "processes (logs and configs in " << p.dir << "):\n";
    for (const auto& s : p.services) o << "  " << s.description << "\n";
    o << "  " << p.plant_steps << " plant steps in " << Fmt("%.1f", p.wall_s) << " s wall time\n";
    if (!p.failed_service.empty()) o << "FAILED: " << p.failed_service << "\n";
    for (const auto& t : p.timing) o << "  timing of " << t.source << ": " << t.Summary() << "\n";
    if (!p.monitor.empty()) {
      o << "estimates against the ground truth (derivlab-monitor; delay = least-squares shift over the run,\n"
           "predicted by Theorem 1: T/2 for M = j, 0 for M = j + 1):\n"
           "  variant       ch   j M  T [ms]   delay meas / pred [ms]      RMSE     noise std\n";
      for (const auto& m : p.monitor) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "  %-12s  %-3s  %d %d  %6.1f   %8.2f / %6.2f          %9.4g  %9.4g\n",
                      m.id.c_str(), m.channel.c_str(), m.deriv, m.order, m.window_s * 1e3,
                      m.delay_measured_s * 1e3, m.delay_predicted_s * 1e3, m.rmse, m.noise_std_measured);
        o << buf;
      }
    }
    if (!p.monitor_note.empty()) o << p.monitor_note << "\n";
  }
  o << "files:";
  for (const auto& f : files) o << " " << f;
  o << " " << report_json << "\n";
  if (!plot_note.empty()) o << "note: " << plot_note << "\n";
  return o.str();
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

ScenarioReport WriteScenarioReport(const ScenarioReportInputs& in) {
  ScenarioReport rep = ScenarioReport::From(in);
  const bool png = in.plots && plot::GnuplotAvailable();
  const bool faulty = in.faults.kind() != pd::FaultKind::kNone;
  try {
    rep.files = WriteFigures(in.dir, *in.run, faulty ? in.fault_free : nullptr, png);
    if (!png) rep.plot_note = in.plots ? "gnuplot not available: CSV only" : "plots skipped (--no-plot)";
  } catch (const std::exception& e) {
    rep.plot_note = std::string("plots failed: ") + e.what();
  }
  if (rep.ab && png) {
    try {
      WriteAbFigure(in.dir, in, rep);
      rep.files.push_back((in.dir / "ab_velocity_order.png").string());
    } catch (const std::exception& e) {
      rep.plot_note += std::string(" A/B plot failed: ") + e.what();
    }
  }
  {
    std::ofstream f(in.dir / "report.json");
    f << rep.ToJson().dump(2) << "\n";
  }
  {
    std::ofstream f(in.dir / "report.txt");
    f << rep.ToText();
  }
  return rep;
}

}  // namespace derivlab::lab

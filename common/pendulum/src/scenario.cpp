#include "derivlab/pendulum/scenario.h"

#include "derivlab/pendulum/score.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

namespace derivlab::pendulum {

LabDesigns DesignLab(const PendulumParams& params) {
  LabDesigns d;
  d.side_step = DesignTrajectory(params, SideStepSpec());
  d.swing_up = DesignTrajectory(params, SwingUpSpec());
  return d;
}

ScenarioConfig ScenarioConfig::Default() {
  ScenarioConfig c;
  const TrajectorySpec side = SideStepSpec();
  c.plant.initial.t_s = side.t0_s;
  c.plant.initial.x_m = side.x_start_m;
  c.plant.initial.phi_rad = side.phi_start_rad;
  c.plant.initial.omega_rad_s = 0.0;
  return c;
}

void AppendTrace(ScenarioResult& r, const TraceSample& s, const LabDesigns& designs) {
  r.t_s.push_back(s.t_s);
  r.x_m_true.push_back(s.x_true_m);
  r.phi_true.push_back(s.phi_true_rad);
  r.x_meas.push_back(s.x_meas_m);
  r.phi_meas.push_back(s.phi_meas_rad);
  r.u_cmd.push_back(s.u_cmd_m_s);
  r.alpha_true.push_back(s.alpha_true_rad_s2);
  r.alpha_star.push_back(s.t_s <= designs.side_step.end_s() ? designs.side_step.Alpha(s.t_s) : 0.0);
  r.phase.push_back(static_cast<int>(s.phase));
}

ScenarioResult RunScenario(const ScenarioConfig& cfg, const LabDesigns& designs) {
  const double ts = cfg.plant.ts_s;
  PendulumPlant plant(cfg.plant);
  const PendulumParams& pp = cfg.plant.params;
  SideStepDiagnosis diag(pp, designs.side_step, cfg.plant.sensors, cfg.diagnosis);
  PendulumController ctrl(pp, designs.side_step, designs.swing_up, cfg.controller);

  const int n_diag = estimator::DesignSpec::SamplesForWindow(cfg.diagnosis.window_s, ts);
  estimator::StreamConfig dcfg{cfg.diagnosis.order, n_diag, ts, estimator::EvalPoint::End()};
  estimator::StreamingEstimator diag_x(dcfg), diag_phi(dcfg);
  estimator::StreamingEstimator vel_x(cfg.velocity.stream), vel_phi(cfg.velocity.stream);
  std::unique_ptr<estimator::StreamingEstimator> bak_x, bak_phi;
  if (cfg.backup) {
    bak_x = std::make_unique<estimator::StreamingEstimator>(cfg.backup->stream);
    bak_phi = std::make_unique<estimator::StreamingEstimator>(cfg.backup->stream);
  }
  std::vector<estimator::StreamingEstimator> fig;
  for (double w : cfg.figure_windows_s) {
    fig.emplace_back(estimator::StreamConfig{2, estimator::DesignSpec::SamplesForWindow(w, ts), ts, estimator::EvalPoint::End()});
  }

  ScenarioResult r;
  r.diagnosis = cfg.diagnosis;
  r.alpha_hat.resize(fig.size());
  r.figure_windows_s = cfg.figure_windows_s;
  r.side_step_summary = designs.side_step.report().Summary("side-step");
  r.swing_up_summary = designs.swing_up.report().Summary("swing-up");
  r.velocity_source = cfg.velocity.name;
  bool primary_ok = true;
  bool decided = false;
  const double t_end = ScenarioEnd_s(cfg, designs);
  const long steps = std::lround((t_end - cfg.plant.initial.t_s) / ts);
  r.cart_min_m = r.cart_max_m = plant.truth().x_m;
  for (long k = 0; k <= steps; ++k) {
    const Measurement m = plant.Measure();
    const double t = m.t_s;
    const estimator::Estimate& ex = diag_x.Update(t, m.x_m);
    const estimator::Estimate& ep = diag_phi.Update(t, m.phi_rad);
    if (!decided) {
      if (ex.ready() && ep.ready()) diag.Add(t, m.x_m, m.phi_rad, ex.d[1], ep.d[1], ep.d[2]);
      if (diag.ReadyAt(t)) {
        decided = true;
        r.report = diag.Decide();
        if (cfg.deliver_report) ctrl.OnFaultReport(r.report, t);
      }
    }
    const estimator::Estimate& vx = vel_x.Update(t, m.x_m);
    const estimator::Estimate& vp = vel_phi.Update(t, m.phi_rad);
    const estimator::Estimate* bx = bak_x ? &bak_x->Update(t, m.x_m) : nullptr;
    const estimator::Estimate* bp = bak_phi ? &bak_phi->Update(t, m.phi_rad) : nullptr;
    if (primary_ok && std::isfinite(cfg.primary_lost_at_s) && t >= cfg.primary_lost_at_s) {
      primary_ok = false;
      r.events.push_back("primary velocity source \"" + cfg.velocity.name + "\" lost" +
                         (cfg.backup ? ", switching to backup \"" + cfg.backup->name + "\"" :
                                       ", no backup"));
      r.velocity_source = cfg.backup ? cfg.backup->name : "none";
    }
    ControlInput in;
    in.t_s = t;
    in.x_m = m.x_m;
    in.phi_m = m.phi_rad;
    if (primary_ok) {
      in.xdot_hat = vx.d[1];
      in.phidot_hat = vp.d[1];
      in.estimates_ok = vx.ready() && vp.ready();
    } else if (bx && bp) {
      in.xdot_hat = bx->d[1];
      in.phidot_hat = bp->d[1];
      in.estimates_ok = bx->ready() && bp->ready();
    } else {
      in.estimates_ok = false;
    }
    for (std::size_t i = 0; i < fig.size(); ++i) {
      const estimator::Estimate& e = fig[i].Update(t, m.phi_rad);
      r.alpha_hat[i].push_back(e.ready() ? e.d[2] : std::numeric_limits<double>::quiet_NaN());
    }
    const Command c = ctrl.Step(in);
    const PendulumState& s = plant.truth();
    AppendTrace(r, {t, s.x_m, s.phi_rad, m.x_m, m.phi_rad, c.u_m_s, s.alpha_rad_s2, ctrl.phase()}, designs);
    if (k == steps) break;
    if (cfg.on_step) cfg.on_step(t);
    if (std::isfinite(cfg.kick_at_s) && std::abs(t - cfg.kick_at_s) < ts / 2) {
      plant.Kick(cfg.kick_omega_rad_s);
      r.events.push_back("tap on the pole: phi' += " + std::to_string(cfg.kick_omega_rad_s) + " rad/s");
    }
    const StepStatus st = plant.Step(c);
    r.cart_min_m = std::min(r.cart_min_m, plant.truth().x_m);
    r.cart_max_m = std::max(r.cart_max_m, plant.truth().x_m);
    if (st == StepStatus::kRailHit) {
      r.rail_hit = true;
      std::ostringstream s2;
      s2 << "t=" << plant.truth().t_s << " cart hit the rail end at x = " << plant.truth().x_m << " m";
      r.events.push_back(s2.str());
      break;
    }
  }
  r.report_received = ctrl.report_received();
  r.final_phase = ctrl.phase();
  r.residuals = diag.Residuals();
  r.rejected_samples = diag_x.counters().rejected() + diag_phi.counters().rejected();
  for (const auto& e : ctrl.events()) r.events.push_back(e);
  r.final_angle_rad = WrapAngle(r.phi_true.back());
  std::string failure;
  if (r.rail_hit) {
    failure = "failure: the cart hit the rail";
  } else if (r.t_s.back() < t_end - 1e-6) {
    failure = "failure: stopped early";
  } else if (r.final_phase != Phase::kStabilise) {
    failure = std::string("failure: ended in phase ") + ToString(r.final_phase) + ": " + ctrl.stop_reason();
  }
  // x_ref is in the compensated frame, about the true x.
  ScoreRun(cfg, designs, ctrl.x_ref_m(), failure, r);
  return r;
}

}  // namespace derivlab::pendulum

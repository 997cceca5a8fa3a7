#include "derivlab/pendulum/score.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace derivlab::pendulum {

double ScenarioEnd_s(const ScenarioConfig& cfg, const LabDesigns& designs) {
  return designs.swing_up.end_s() + cfg.stabilise_s;
}

void ScoreRun(const ScenarioConfig& cfg, const LabDesigns& designs, double x_ref_m, const std::string& failure,
              ScenarioResult& r) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const double lqr_start = designs.swing_up.end_s();
  const double t_end = ScenarioEnd_s(cfg, designs);
  double mx = 0.0, sq = 0.0;
  int nq = 0;
  double settle = kNaN;
  double recover = kNaN;
  double cart_sq = 0.0;
  int cart_n = 0;
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    const double a = std::abs(WrapAngle(r.phi_true[i]));
    if (r.t_s[i] >= lqr_start) {
      r.max_abs_angle_stabilise_rad = std::max(r.max_abs_angle_stabilise_rad, a);
      const double dx = r.x_m_true[i] - x_ref_m;
      cart_sq += dx * dx;
      ++cart_n;
    }
    if (std::isfinite(cfg.kick_at_s) && r.t_s[i] > cfg.kick_at_s) {
      if (a >= 0.01) recover = kNaN;
      else if (std::isnan(recover)) recover = r.t_s[i] - cfg.kick_at_s;
    }
    if (r.t_s[i] >= lqr_start) {
      if (a >= cfg.success_angle_rad) settle = kNaN;
      else if (std::isnan(settle)) settle = r.t_s[i] - lqr_start;
    }
    if (r.t_s[i] >= t_end - cfg.success_window_s - 1e-9) {
      mx = std::max(mx, a);
      sq += a * a;
      ++nq;
    }
  }
  r.settle_time_s = settle;
  r.kick_recovery_s = recover;
  r.rms_cart_stabilise_m = cart_n > 0 ? std::sqrt(cart_sq / cart_n) : 0.0;
  // A run that ended (rail hit) before the success window has no figures for it.
  r.max_abs_angle_last_s_rad = nq > 0 ? mx : kNaN;
  r.rms_angle_last_s_rad = nq > 0 ? std::sqrt(sq / nq) : kNaN;
  std::ostringstream why;
  if (!failure.empty()) {
    why << failure;
  } else if (mx >= cfg.success_angle_rad) {
    why << "failure: |phi| reached " << mx << " rad in the last " << cfg.success_window_s << " s";
  } else {
    why << "success";
    r.success = true;
  }
  r.outcome = why.str();
}

}  // namespace derivlab::pendulum

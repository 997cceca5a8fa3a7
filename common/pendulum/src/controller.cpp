#include "derivlab/pendulum/controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace derivlab::pendulum {

const char* ToString(Phase p) {
  switch (p) {
    case Phase::kSideStep: return "side-step";
    case Phase::kSwingUp: return "swing-up";
    case Phase::kStabilise: return "stabilise";
    case Phase::kHold: return "hold";
    case Phase::kSafeStop: return "safe-stop";
  }
  return "?";
}

void ControllerConfig::Validate() const {
  lqr.Validate();
  if (!(ts_s > 0.0)) {
    std::ostringstream s;
    s << "controller: ts_s " << ts_s << " must be > 0";
    throw std::invalid_argument(s.str());
  }
  if (!(safe_stop_decel_m_s2 > 0.0)) {
    std::ostringstream s;
    s << "controller: safe_stop_decel_m_s2 " << safe_stop_decel_m_s2 << " must be > 0";
    throw std::invalid_argument(s.str());
  }
}

PendulumController::PendulumController(const PendulumParams& params, const Trajectory& side_step,
                                       const Trajectory& swing_up, const ControllerConfig& config)
    : params_(params), side_(side_step), up_(swing_up), config_(config) {
  config_.Validate();
  k_ = UprightLqrGain(params_, config_.lqr);
}

void PendulumController::Log(double t, const std::string& what) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "t=%+.3f ", t);
  events_.push_back(buf + what);
}

void PendulumController::OnFaultReport(const FaultReport& report, double now_s) {
  if (have_report_) return;
  if (now_s > up_.t0_s() + 1e-9 || phase_ != Phase::kSideStep) {
    Log(now_s, "late fault report ignored (deadline t = 0)");
    return;
  }
  if (!report.valid) {
    Log(now_s, "invalid fault report ignored: " + report.reason);
    return;
  }
  have_report_ = true;
  report_ = report;
  if (config_.compensate) {
    fa_ = report.comp_fa();
    fx_ = report.comp_fx_m();
    fphi_ = report.comp_fphi_rad();
  }
  std::ostringstream s;
  s << "fault report: " << ToString(report.kind);
  if (report.kind != FaultKind::kNone) s << " " << report.estimate;
  s << (config_.compensate ? " (compensating)" : " (compensation off)");
  Log(now_s, s.str());
}

void PendulumController::SafeStop(const std::string& why, double now_s) {
  if (phase_ == Phase::kSafeStop) return;
  phase_ = Phase::kSafeStop;
  stop_reason_ = why;
  Log(now_s, "safe stop: " + why);
}

Command PendulumController::Decelerate() {
  Command c;
  c.u_m_s = u_next_;
  const double amax = config_.safe_stop_decel_m_s2;
  c.u_dot_m_s2 = std::clamp(-u_next_ / config_.ts_s, -amax, amax);
  u_next_ = c.u_m_s + c.u_dot_m_s2 * config_.ts_s;
  if (std::abs(u_next_) < 1e-12) u_next_ = 0.0;
  return c;
}

Command PendulumController::Step(const ControlInput& in) {
  const double t = in.t_s;
  const double ts = config_.ts_s;
  if (phase_ == Phase::kSideStep && t >= up_.t0_s() - 1e-9) {
    if (!have_report_) {
      phase_ = Phase::kHold;
      stop_reason_ = "no valid fault report by the deadline t = 0: holding the cart still";
      Log(t, stop_reason_);
    } else {
      phase_ = Phase::kSwingUp;
      x_shift_m_ = (in.x_m - fx_) - up_.X(up_.t0_s());
      Log(t, "swing-up");
    }
  }
  if (phase_ == Phase::kSwingUp && t >= up_.end_s() - 1e-9) {
    phase_ = Phase::kStabilise;
    x_ref_m_ = up_.X(up_.end_s()) + x_shift_m_;
    u_next_ = 0.0;
    Log(t, "stabilise (LQR)");
  }
  Command c;
  switch (phase_) {
    case Phase::kSideStep:
      c = side_.CommandAt(t, ts);
      c.u_m_s /= fa_;
      c.u_dot_m_s2 /= fa_;
      u_next_ = c.u_m_s + c.u_dot_m_s2 * ts;
      return c;
    case Phase::kSwingUp:
      c = up_.CommandAt(t, ts);
      c.u_m_s /= fa_;
      c.u_dot_m_s2 /= fa_;
      u_next_ = c.u_m_s + c.u_dot_m_s2 * ts;
      return c;
    case Phase::kStabilise: {
      if (!in.estimates_ok) {
        SafeStop("velocity estimates unavailable during stabilisation", t);
        return Decelerate();
      }
      Eigen::Vector4d e;
      e << (in.x_m - fx_) - x_ref_m_, in.xdot_hat, WrapAngle(in.phi_m - fphi_), in.phidot_hat;
      const double a = -k_.dot(e);
      c.u_m_s = u_next_;
      c.u_dot_m_s2 = a / fa_;
      if (!std::isfinite(c.u_dot_m_s2)) c.u_dot_m_s2 = 0.0;
      u_next_ = c.u_m_s + c.u_dot_m_s2 * ts;
      return c;
    }
    case Phase::kHold:
    case Phase::kSafeStop:
      return Decelerate();
  }
  return c;
}

}  // namespace derivlab::pendulum

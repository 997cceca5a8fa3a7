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
  if (feedback_plan_steps < 0) {
    std::ostringstream s;
    s << "controller: feedback_plan_steps " << feedback_plan_steps << " must be >= 0";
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
  // Zero-order hold of a over Ts: [Φ Γ] = top rows of exp([A B; 0 0]·Ts) (Taylor series; the
  // norm of the argument is far below 1 at the lab's Ts).
  const LinearModel m = UprightModel(params_);
  Eigen::Matrix<double, 5, 5> z = Eigen::Matrix<double, 5, 5>::Zero();
  z.topLeftCorner<4, 4>() = m.a * config_.ts_s;
  z.topRightCorner<4, 1>() = m.b * config_.ts_s;
  Eigen::Matrix<double, 5, 5> term = Eigen::Matrix<double, 5, 5>::Identity();
  Eigen::Matrix<double, 5, 5> expz = term;
  for (int n = 1; n <= 16; ++n) {
    term = term * z / n;
    expz += term;
  }
  phi_cl_ = expz.topLeftCorner<4, 4>() - expz.topRightCorner<4, 1>() * k_;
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

Command PendulumController::Decelerate(double& u_next) const {
  Command c;
  c.u_m_s = u_next;
  const double amax = config_.safe_stop_decel_m_s2;
  c.u_dot_m_s2 = std::clamp(-u_next / config_.ts_s, -amax, amax);
  u_next = c.u_m_s + c.u_dot_m_s2 * config_.ts_s;
  if (std::abs(u_next) < 1e-12) u_next = 0.0;
  return c;
}

Command PendulumController::Feedforward(const Trajectory& tr, double t_s, double& u_next) const {
  Command c = tr.CommandAt(t_s, config_.ts_s);
  c.u_m_s /= fa_;
  c.u_dot_m_s2 /= fa_;
  u_next = c.u_m_s + c.u_dot_m_s2 * config_.ts_s;
  return c;
}

Command PendulumController::Lqr(const Eigen::Vector4d& e, double& u_next) const {
  const double a = -k_.dot(e);
  Command c;
  c.u_m_s = u_next;
  c.u_dot_m_s2 = a / fa_;
  if (!std::isfinite(c.u_dot_m_s2)) c.u_dot_m_s2 = 0.0;
  u_next = c.u_m_s + c.u_dot_m_s2 * config_.ts_s;
  return c;
}

Command PendulumController::Step(const ControlInput& in) {
  last_ = Compute(in);
  last_t_s_ = in.t_s;
  stepped_ = true;
  return last_;
}

std::size_t PendulumController::Plan(std::span<Command> out) {
  if (!stepped_ || out.empty()) return 0;
  out[0] = last_;
  if (planned_.size() != out.size() || planned_fa_ != fa_ || planned_report_ != have_report_) {
    planned_.assign(out.size(), PlannedEntry{});
    planned_fa_ = fa_;
    planned_report_ = have_report_;
  }
  const auto n = static_cast<long long>(out.size());
  // The feed-forward of trajectory `tr` for step `step` at t, from the ring when known.
  const auto feedforward = [&](const Trajectory& tr, long long step, double t, double& u_next) {
    PlannedEntry& e = planned_[static_cast<std::size_t>(((step % n) + n) % n)];
    if (!e.valid || e.step != step) e = {step, true, Feedforward(tr, t, u_next)};
    u_next = e.c.u_m_s + e.c.u_dot_m_s2 * config_.ts_s;
    return e.c;
  };
  const long long step0 = std::llround(last_t_s_ / config_.ts_s);
  Phase phase = phase_;
  double u_next = u_next_;
  Eigen::Vector4d e = last_e_;
  int predicted = 0;  // stabilisation steps predicted so far
  for (std::size_t i = 1; i < out.size(); ++i) {
    const double t = last_t_s_ + static_cast<double>(i) * config_.ts_s;
    // The phase changes Step() makes (a report after this plan is not foreseen).
    if (phase == Phase::kSideStep && t >= up_.t0_s() - 1e-9) phase = have_report_ ? Phase::kSwingUp : Phase::kHold;
    if (phase == Phase::kSwingUp && t >= up_.end_s() - 1e-9) {
      phase = Phase::kStabilise;
      u_next = 0.0;
      e.setZero();  // the swing-up's nominal end: upright at rest at x_ref
    } else if (phase == Phase::kStabilise) {
      e = phi_cl_ * e;  // the closed loop over the previous step (a = −K·e held over Ts)
    }
    switch (phase) {
      case Phase::kSideStep: out[i] = feedforward(side_, step0 + static_cast<long long>(i), t, u_next); break;
      case Phase::kSwingUp: out[i] = feedforward(up_, step0 + static_cast<long long>(i), t, u_next); break;
      case Phase::kStabilise:
        if (predicted++ >= config_.feedback_plan_steps) return i;
        out[i] = Lqr(e, u_next);
        break;
      case Phase::kHold:
      case Phase::kSafeStop: out[i] = Decelerate(u_next); break;
    }
  }
  return out.size();
}

Command PendulumController::Compute(const ControlInput& in) {
  const double t = in.t_s;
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
  switch (phase_) {
    case Phase::kSideStep: return Feedforward(side_, t, u_next_);
    case Phase::kSwingUp: return Feedforward(up_, t, u_next_);
    case Phase::kStabilise: {
      if (!in.estimates_ok) {
        SafeStop("velocity estimates unavailable during stabilisation", t);
        return Decelerate(u_next_);
      }
      Eigen::Vector4d e;
      e << (in.x_m - fx_) - x_ref_m_, in.xdot_hat, WrapAngle(in.phi_m - fphi_), in.phidot_hat;
      last_e_ = e;
      return Lqr(e, u_next_);
    }
    case Phase::kHold:
    case Phase::kSafeStop:
      return Decelerate(u_next_);
  }
  return Command{};
}

}  // namespace derivlab::pendulum

#include "derivlab/pendulum/model.h"

#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <boost/numeric/odeint.hpp>

namespace derivlab::pendulum {
namespace {

[[noreturn]] void Bad(const std::string& field, double value, const std::string& why) {
  std::ostringstream s;
  s << field << " " << value << " " << why;
  throw std::invalid_argument(s.str());
}

void RequirePositive(const char* field, double v) {
  if (!std::isfinite(v) || v <= 0.0) Bad(field, v, "must be positive and finite");
}
void RequireNonNegative(const char* field, double v) {
  if (!std::isfinite(v) || v < 0.0) Bad(field, v, "must be non-negative and finite");
}

double Quantise(double value, double step) {
  if (step <= 0.0) return value;
  return step * std::round(value / step);
}

}  // namespace

void PendulumParams::Validate() const {
  RequirePositive("j_over_m_m2", j_over_m_m2);
  RequirePositive("l_m", l_m);
  RequireNonNegative("d_per_s", d_per_s);
  RequirePositive("g_m_s2", g_m_s2);
}

const char* ToString(FaultKind kind) {
  switch (kind) {
    case FaultKind::kNone: return "none";
    case FaultKind::kActuator: return "actuator";
    case FaultKind::kXOffset: return "x-offset";
    case FaultKind::kPhiOffset: return "phi-offset";
  }
  return "?";
}

FaultKind PendulumFaults::kind() const {
  if (actuator_gain != 1.0) return FaultKind::kActuator;
  if (x_offset_m != 0.0) return FaultKind::kXOffset;
  if (phi_offset_rad != 0.0) return FaultKind::kPhiOffset;
  return FaultKind::kNone;
}

void PendulumFaults::Validate() const {
  RequirePositive("actuator_gain", actuator_gain);
  if (!std::isfinite(x_offset_m)) Bad("x_offset_m", x_offset_m, "must be finite");
  if (!std::isfinite(phi_offset_rad)) Bad("phi_offset_rad", phi_offset_rad, "must be finite");
  const int n = (actuator_gain != 1.0) + (x_offset_m != 0.0) + (phi_offset_rad != 0.0);
  if (n > 1) {
    throw std::invalid_argument(
        "faults: at most one fault at a time (actuator_gain, x_offset_m, phi_offset_rad)");
  }
}

PendulumFaults PendulumFaults::Parse(const std::string& text) {
  PendulumFaults f;
  if (text == "none") return f;
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    throw std::invalid_argument("fault \"" + text +
                                "\" is not none, actuator:F, x-offset:M or phi-offset:RAD");
  }
  const std::string kind = text.substr(0, colon);
  const std::string num = text.substr(colon + 1);
  double value = 0.0;
  try {
    std::size_t used = 0;
    value = std::stod(num, &used);
    if (used != num.size() || !std::isfinite(value)) throw std::invalid_argument("x");
  } catch (const std::exception&) {
    throw std::invalid_argument("fault \"" + text + "\": \"" + num + "\" is not a number");
  }
  if (kind == "actuator") {
    if (value <= 0.0) throw std::invalid_argument("fault \"" + text + "\": f_a must be > 0");
    f.actuator_gain = value;
  } else if (kind == "x-offset") {
    f.x_offset_m = value;
  } else if (kind == "phi-offset") {
    f.phi_offset_rad = value;
  } else {
    throw std::invalid_argument("fault \"" + text + "\": kind \"" + kind +
                                "\" is not actuator, x-offset or phi-offset");
  }
  return f;
}

double SensorSpec::angle_step_rad() const { return 2.0 * std::numbers::pi / angle_counts_per_rev; }

double SensorSpec::angle_noise_var_rad2() const {
  const double q = angle_step_rad();
  return angle_noise_std_rad * angle_noise_std_rad + q * q / 12.0;
}

double SensorSpec::cart_noise_var_m2() const {
  const double q = cart_resolution_m;
  return cart_noise_std_m * cart_noise_std_m + q * q / 12.0;
}

void SensorSpec::Validate() const {
  if (angle_counts_per_rev < 1) Bad("angle_counts_per_rev", angle_counts_per_rev, "must be >= 1");
  RequireNonNegative("cart_resolution_m", cart_resolution_m);
  RequireNonNegative("angle_noise_std_rad", angle_noise_std_rad);
  RequireNonNegative("cart_noise_std_m", cart_noise_std_m);
}

void PlantConfig::Validate() const {
  params.Validate();
  faults.Validate();
  sensors.Validate();
  RequirePositive("ts_s", ts_s);
  if (substeps < 1) Bad("substeps", substeps, "must be >= 1");
  RequirePositive("rail_half_length_m", rail_half_length_m);
  if (!std::isfinite(initial.x_m) || std::abs(initial.x_m) >= rail_half_length_m) {
    Bad("initial.x_m", initial.x_m, "must lie inside the rail");
  }
  if (!std::isfinite(initial.phi_rad)) Bad("initial.phi_rad", initial.phi_rad, "must be finite");
  if (!std::isfinite(initial.omega_rad_s)) {
    Bad("initial.omega_rad_s", initial.omega_rad_s, "must be finite");
  }
}

double PoleAcceleration(const PendulumParams& p, double phi_rad, double omega_rad_s,
                        double cart_accel_m_s2) {
  // eq. (37) with u̇·f_a the actual cart acceleration.
  return (p.g_m_s2 * p.l_m * std::sin(phi_rad) - p.l_m * cart_accel_m_s2 * std::cos(phi_rad)) /
             p.j_over_m_m2 -
         p.d_per_s * omega_rad_s;
}

PendulumPlant::PendulumPlant(const PlantConfig& config)
    : config_(config), state_(config.initial), rng_(config.sensors.seed) {
  config_.Validate();
  state_.v_m_s = 0.0;
  state_.alpha_rad_s2 = PoleAcceleration(config_.params, state_.phi_rad, state_.omega_rad_s, 0.0);
}

StepStatus PendulumPlant::Step(const Command& command) {
  if (rail_hit_) return StepStatus::kStopped;
  Command c = command;
  if (!std::isfinite(c.u_m_s) || !std::isfinite(c.u_dot_m_s2)) {
    ++bad_commands_;
    c = Command{};
  }
  const double fa = config_.faults.actuator_gain;
  const PendulumParams& p = config_.params;
  const double t0 = state_.t_s;
  using State = std::array<double, 3>;  // x, φ, φ'
  State s{state_.x_m, state_.phi_rad, state_.omega_rad_s};
  const double accel = c.u_dot_m_s2 * fa;
  auto rhs = [&](const State& y, State& dy, double t) {
    dy[0] = fa * (c.u_m_s + c.u_dot_m_s2 * (t - t0));  // eq. (38)
    dy[1] = y[2];
    dy[2] = PoleAcceleration(p, y[1], y[2], accel);     // eq. (37)
  };
  boost::numeric::odeint::runge_kutta4<State> stepper;
  const double h = config_.ts_s / config_.substeps;
  double t = t0;
  for (int i = 0; i < config_.substeps; ++i) {
    stepper.do_step(rhs, s, t, h);
    t = t0 + (i + 1) * h;
  }
  state_.t_s = t0 + config_.ts_s;
  state_.x_m = s[0];
  state_.phi_rad = s[1];
  state_.omega_rad_s = s[2];
  state_.v_m_s = fa * (c.u_m_s + c.u_dot_m_s2 * config_.ts_s);
  state_.alpha_rad_s2 = PoleAcceleration(p, s[1], s[2], accel);
  if (std::abs(state_.x_m) >= config_.rail_half_length_m) {
    rail_hit_ = true;
    return StepStatus::kRailHit;
  }
  return StepStatus::kOk;
}

Measurement PendulumPlant::Measure() {
  const SensorSpec& sp = config_.sensors;
  Measurement m;
  m.t_s = state_.t_s;
  const double nx = sp.cart_noise_std_m * normal_(rng_);
  const double nphi = sp.angle_noise_std_rad * normal_(rng_);
  m.x_m = Quantise(state_.x_m + nx, sp.cart_resolution_m) + config_.faults.x_offset_m;
  m.phi_rad = Quantise(state_.phi_rad + nphi, sp.angle_step_rad()) + config_.faults.phi_offset_rad;
  return m;
}

double WrapAngle(double rad) {
  double a = std::remainder(rad, 2.0 * std::numbers::pi);
  if (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

}  // namespace derivlab::pendulum

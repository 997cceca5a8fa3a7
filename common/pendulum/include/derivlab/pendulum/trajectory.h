#pragma once
/// @file
/// Trajectory design for the pendulum lab (Section V-B): the diagnostic side-step and the
/// swing-up, each a boundary-value problem for eq. (37) solved by shooting.
///
/// The cart trajectory on t ∈ [t0, t0 + T], τ = (t − t0)/T, s = 2τ − 1, is
///   x(t) = x_start + (x_end − x_start)·S(τ) + Σ_k p_k·ψ_k(s)      (+ p_e·S(τ) if the end is free)
/// with S(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ (a set-point transition whose velocity, acceleration and
/// jerk vanish at both ends) and ψ_k(s) = (1 − s²)⁴·P_k(s) (Legendre P_k), which vanish with
/// three derivatives at both ends, so the cart is at rest at both ends whatever p is.
/// The free parameters p are found by sequential quadratic programming: minimise
///   w_range·(1/T)∫(x − x_centre)²dt + w_accel·(1/T)∫ẍ²dt + ε·|p|²
/// subject to the angle's boundary conditions φ(T) = φ_end, φ'(T) = ω_end, with the Jacobian from
/// the variational equations of eq. (37) integrated alongside (Boost.Odeint RK4). A continuation
/// in the end angle (from φ_start to φ_end in `continuation_steps` steps) gives Newton a start
/// inside its basin for the swing-up.

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "derivlab/pendulum/model.h"

namespace derivlab::pendulum {

/// A trajectory the designer could not produce; the message says which and why.
class DesignError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The boundary-value problem and the designer's settings.
struct TrajectorySpec {
  std::string name = "trajectory";  ///< used in messages ("side-step", "swing-up")
  double t0_s = 0.0;                ///< start time
  double duration_s = 2.0;          ///< T
  double x_start_m = 0.0;
  double x_end_m = 0.0;             ///< set-point end (the initial guess if free_end_position)
  bool free_end_position = false;   ///< let the designer move the end position
  double phi_start_rad = 3.141592653589793;
  double omega_start_rad_s = 0.0;
  double phi_end_rad = 3.141592653589793;
  double omega_end_rad_s = 0.0;
  int shape_functions = 4;          ///< number of ψ_k (the free parameters, plus p_e)
  double ts_s = 1e-3;               ///< integration step and sampling of the nominal trajectory
  double rail_half_length_m = 0.8;
  double margin_m = 0.1;            ///< the cart must stay within ±(rail − margin)
  double x_centre_m = 0.0;          ///< where the range term pulls the cart
  double range_weight = 1.0;        ///< w_range (1/m²)
  double accel_weight = 1e-3;       ///< w_accel (s⁴/m²)
  double param_weight = 1e-6;       ///< ε
  int continuation_steps = 1;       ///< homotopy steps in the end angle (1 = none)
  int max_iterations = 60;          ///< SQP iterations per continuation step
  double tolerance = 1e-9;          ///< boundary error |φ(T) − φ_end| + |φ'(T) − ω_end| to accept
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// What the designer found.
struct DesignReport {
  bool converged = false;
  int iterations = 0;              ///< SQP iterations in total
  double boundary_error = 0.0;     ///< |φ(T) − φ_end| + |φ'(T) − ω_end| (rad, rad/s)
  double x_min_m = 0.0;
  double x_max_m = 0.0;
  double peak_velocity_m_s = 0.0;
  double peak_accel_m_s2 = 0.0;
  double peak_omega_rad_s = 0.0;
  /// One line: "side-step: converged in 5 iterations, boundary error 1e-12, cart [..] m, ...".
  std::string Summary(const std::string& name) const;
};

/// The side-step of the paper: hanging rest at x = 0.6 m → hanging rest at x = −0.15 m,
/// −2.0 ≤ t ≤ 0.
TrajectorySpec SideStepSpec();
/// The swing-up of the paper: hanging rest at x = −0.15 m → upright rest, 0 ≤ t ≤ 2.1.
TrajectorySpec SwingUpSpec();

/// A designed trajectory: the cart's x*, ẋ* = u*, ẍ* = u̇* (analytic) and the nominal pole
/// angle φ*, φ'*, φ''* of eq. (37) under it (sampled every Ts, linearly interpolated).
/// Outside [t0, t0 + T] the cart and pole hold their end values (at rest).
class Trajectory {
 public:
  Trajectory() = default;
  double t0_s() const noexcept { return t0_s_; }
  double duration_s() const noexcept { return duration_s_; }
  double end_s() const noexcept { return t0_s_ + duration_s_; }
  double X(double t_s) const;       ///< x*(t) (m)
  double V(double t_s) const;       ///< u*(t) = ẋ*(t) (m/s)
  double A(double t_s) const;       ///< u̇*(t) = ẍ*(t) (m/s²)
  double Phi(double t_s) const;     ///< φ*(t) (rad)
  double Omega(double t_s) const;   ///< φ'*(t) (rad/s)
  double Alpha(double t_s) const;   ///< φ''*(t) (rad/s²)
  /// The plant command for the interval [t_s, t_s + ts_s]: u = u*(t), u̇ = (u*(t+Ts) − u*(t))/Ts,
  /// so the plant's velocity ramp reproduces x* exactly at the sampling instants.
  Command CommandAt(double t_s, double ts_s) const;
  const DesignReport& report() const noexcept { return report_; }
  const Eigen::VectorXd& parameters() const noexcept { return params_; }

 private:
  friend Trajectory DesignTrajectory(const PendulumParams&, const TrajectorySpec&);
  double Cart(double t_s, int deriv) const;
  double Sample(const std::vector<double>& v, double t_s) const;
  double t0_s_ = 0.0;
  double duration_s_ = 1.0;
  double x_start_m_ = 0.0;
  double x_step_m_ = 0.0;   // x_end − x_start (+ p_e when the end is free)
  Eigen::VectorXd params_;  // p_k of ψ_k (without p_e)
  double ts_s_ = 1e-3;
  std::vector<double> phi_, omega_, alpha_;
  DesignReport report_;
};

/// Solves the BVP. Throws std::invalid_argument for a bad spec and DesignError naming the
/// trajectory when Newton does not converge or the cart leaves the rail's margin.
Trajectory DesignTrajectory(const PendulumParams& params, const TrajectorySpec& spec);

}  // namespace derivlab::pendulum

#pragma once
/// @file
/// The inverted pendulum on a cart, eq. (37)-(40) of the paper, with its sensors and faults.
///
/// φ is the pole angle from the upright position (hanging is φ = π), x the cart position. The
/// input u is the cart velocity command; the command also carries u̇, the commanded cart
/// acceleration, which drives the pole:
///   φ'' = (m/J)(g·l·sin φ − l·u̇·f_a·cos φ) − d·φ'      eq. (37)
///   ẋ   = u·f_a                                       eq. (38)
///   x_m = x + f_x,  φ_m = φ + f_φ                      eq. (39), (40)
/// Within one sampling interval [t_k, t_k + Ts] the command (u_k, u̇_k) means the velocity ramp
/// u(t) = u_k + u̇_k·(t − t_k), so the cart position and the pole see the same acceleration.

#include <cstdint>
#include <random>
#include <string>

namespace derivlab::pendulum {

/// Physical parameters (SI). Defaults are the identified values of the paper.
struct PendulumParams {
  double j_over_m_m2 = 0.294;  ///< J/m, moment of inertia about the pivot per mass (m²)
  double l_m = 0.43;           ///< pivot to centre of mass (m)
  double d_per_s = 0.064;      ///< viscous friction constant (1/s)
  double g_m_s2 = 9.81;        ///< gravity (m/s²)
  /// Throws std::invalid_argument naming the field and value for a non-positive or non-finite
  /// J/m, l, g or a negative d.
  void Validate() const;
};

/// Which single fault is present.
enum class FaultKind { kNone, kActuator, kXOffset, kPhiOffset };
/// "none", "actuator", "x-offset", "phi-offset".
const char* ToString(FaultKind kind);

/// Constant faults, known only to the plant. At most one differs from healthy.
struct PendulumFaults {
  double actuator_gain = 1.0;  ///< f_a, multiplicative (1 = healthy; 0.8 = 20 % loss)
  double x_offset_m = 0.0;     ///< f_x, additive cart-sensor offset (m)
  double phi_offset_rad = 0.0; ///< f_φ, additive angle-sensor offset (rad)
  /// The fault present (kNone when healthy).
  FaultKind kind() const;
  /// Throws std::invalid_argument when more than one fault is set, f_a ≤ 0 or non-finite values.
  void Validate() const;
  /// Parses "none", "actuator:F" (F = f_a), "x-offset:M" (metres) or "phi-offset:RAD";
  /// throws std::invalid_argument naming the text.
  static PendulumFaults Parse(const std::string& text);
};

/// Sensor model: quantisation of the encoders plus white Gaussian noise (seeded).
struct SensorSpec {
  int angle_counts_per_rev = 4096;   ///< angle encoder resolution
  double cart_resolution_m = 1e-4;   ///< cart encoder step (m)
  double angle_noise_std_rad = 1e-3; ///< σ of the white Gaussian angle noise (rad)
  double cart_noise_std_m = 1e-4;    ///< σ of the white Gaussian cart noise (m)
  std::uint64_t seed = 1;            ///< noise seed
  /// Angle quantisation step q_φ = 2π / counts (rad).
  double angle_step_rad() const;
  /// Variance the estimator theory should use: σ² + q²/12 (rad²), quantisation as white noise.
  double angle_noise_var_rad2() const;
  /// σ² + q²/12 for the cart (m²).
  double cart_noise_var_m2() const;
  /// Throws std::invalid_argument for counts < 1, a negative or non-finite resolution or σ.
  void Validate() const;
};

/// Ground truth of the plant (for evaluation only).
struct PendulumState {
  double t_s = 0.0;
  double x_m = 0.0;            ///< cart position
  double v_m_s = 0.0;          ///< cart velocity ẋ = u·f_a
  double phi_rad = 3.141592653589793;  ///< pole angle from upright
  double omega_rad_s = 0.0;    ///< φ'
  double alpha_rad_s2 = 0.0;   ///< φ''
};

/// One velocity command for one sampling interval.
struct Command {
  double u_m_s = 0.0;       ///< cart velocity at the start of the interval
  double u_dot_m_s2 = 0.0;  ///< cart acceleration during the interval
};

/// The sensors' reading at one instant.
struct Measurement {
  double t_s = 0.0;
  double x_m = 0.0;    ///< x_m = Q(x + noise) + f_x
  double phi_rad = 0.0;///< φ_m = Q(φ + noise) + f_φ
};

/// What one step did.
enum class StepStatus { kOk, kRailHit, kStopped };

/// φ'' from eq. (37) for a cart acceleration `cart_accel_m_s2` (already including f_a).
double PoleAcceleration(const PendulumParams& p, double phi_rad, double omega_rad_s,
                        double cart_accel_m_s2);

/// Plant configuration.
struct PlantConfig {
  PendulumParams params;
  PendulumFaults faults;
  SensorSpec sensors;
  double ts_s = 1e-3;              ///< sampling time
  int substeps = 10;               ///< RK4 sub-steps per sampling interval
  double rail_half_length_m = 0.8; ///< |x| beyond this is a rail hit (failure)
  PendulumState initial;           ///< start state (t, x, φ, φ'); v and α are derived
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// The simulated plant: integrates eq. (37)-(38) with Boost.Odeint's RK4 over `substeps`
/// sub-steps per Ts (the input is smooth within a step, so RK4 is accurate to ~1e-12), and reads
/// the sensors eq. (39)-(40) with quantisation and seeded noise.
class PendulumPlant {
 public:
  /// Throws std::invalid_argument for a bad config.
  explicit PendulumPlant(const PlantConfig& config);

  /// Advances one sampling interval under `command`. After a rail hit the plant stays stopped
  /// and returns kStopped. A non-finite command is not applied (treated as zero) and counted.
  StepStatus Step(const Command& command);
  /// A tap on the pole: adds `delta_omega_rad_s` to φ' (evaluation experiments only).
  void Kick(double delta_omega_rad_s) { state_.omega_rad_s += delta_omega_rad_s; }
  /// Reads the sensors at the current instant (draws noise).
  Measurement Measure();
  const PendulumState& truth() const noexcept { return state_; }
  bool rail_hit() const noexcept { return rail_hit_; }
  std::uint64_t bad_commands() const noexcept { return bad_commands_; }
  const PlantConfig& config() const noexcept { return config_; }

 private:
  PlantConfig config_;
  PendulumState state_;
  bool rail_hit_ = false;
  std::uint64_t bad_commands_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// Wraps an angle to (−π, π].
double WrapAngle(double rad);

}  // namespace derivlab::pendulum

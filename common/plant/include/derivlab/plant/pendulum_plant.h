#pragma once
/// @file
/// The inverted pendulum on a cart (eq. 37-40, derivlab::pendulum::PendulumPlant) as a plant of
/// derivlab-plant: channels x (cart position, m) and phi (angle from upright, rad); truth x with
/// ẋ, ẍ and phi with φ', φ''. The input (u, u̇) of SetInput is the cart velocity command and its
/// derivative, applied from the next step on (ẋ = u·f_a, eq. 38); the plant node feeds it from
/// the ControlCommand topic (LOCKSTEP: the command of step k drives [t_k, t_k + Ts]; REALTIME /
/// AS_FAST_AS_POSSIBLE: zero-order hold of the newest command, u = 0 when commands stop).
///
/// Measure() reads the pendulum's own encoders per channel, eq. (39)-(40):
/// x_m = Q(x + n_x; cart_resolution_m) + f_x and φ_m = Q(φ + n_φ; 2π/angle_counts_per_rev) + f_φ,
/// n white Gaussian with the configured σ (seeded: same seed, same readings). The node's generic
/// sensor model (noise.sigma / noise.quantum) does not apply to the pendulum.
///
/// A rail hit (|x| ≥ rail_half_length_m) ends the experiment: failure() says where and when, and
/// the model no longer moves.

#include <string>
#include <vector>

#include "derivlab/pendulum/model.h"
#include "derivlab/plant/plant_model.h"

namespace derivlab::plant {

class PendulumPlantModel final : public PlantModel {
 public:
  /// `config.ts_s` is the plant's sampling period. Throws std::invalid_argument for a bad config.
  explicit PendulumPlantModel(const pendulum::PlantConfig& config);
  std::string_view kind() const override { return "pendulum"; }
  std::span<const std::string> channels() const override { return channels_; }
  /// Steps the model by whole sampling periods up to `t_s` (relative to the start); after a
  /// rail hit the plant stays where it hit.
  void AdvanceTo(double t_s) override;
  void Truth(std::span<TruthValue> out) const override;
  void SetInput(double u, double u_dot) override { command_ = {u, u_dot}; }
  bool takes_input() const override { return true; }
  /// out[0] = x_m (m), out[1] = φ_m (rad), eq. (39)-(40); draws noise.
  bool Measure(std::span<double> out) override;
  /// "cart hit the rail at t = .. s, x = .. m" after a rail hit, else empty.
  std::string failure() const override;
  bool rail_hit() const { return plant_.rail_hit(); }

 private:
  pendulum::PendulumPlant plant_;
  pendulum::Command command_;
  double t0_s_ = 0.0;
  std::vector<std::string> channels_{"x", "phi"};
};

}  // namespace derivlab::plant

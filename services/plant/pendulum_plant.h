#pragma once
/// @file
/// The inverted pendulum on a cart (eq. 37-40, derivlab::pendulum::PendulumPlant) as a plant of
/// derivlab-plant: channels x (cart position, m) and phi (angle from upright, rad); truth x with
/// ẋ, ẍ and phi with φ', φ''. The input (u, u̇) of SetInput is the cart velocity command and its
/// derivative, applied from the next step on (ẋ = u·f_a, eq. 38).
///
/// Not wired yet in the plant node (needs the lab engineer's node): a ControlCommand reader and
/// a LOCKSTEP pacer (the plant steps when the command for step k arrived), and a per-channel
/// measurement hook so that the encoders (4096 counts/rev, 0.1 mm) and the sensor offsets
/// f_x, f_φ are applied per channel instead of the node's single sigma/quantum. Until then a
/// non-zero offset is refused at load.

#include <string>
#include <vector>

#include "derivlab/pendulum/model.h"
#include "plant_model.h"

namespace derivlab::plant {

class PendulumPlantModel final : public PlantModel {
 public:
  /// `ts_s` is the plant's sampling period. Throws std::invalid_argument for a bad config.
  PendulumPlantModel(const pendulum::PlantConfig& config);
  std::string_view kind() const override { return "pendulum"; }
  std::span<const std::string> channels() const override { return channels_; }
  /// Steps the model by whole sampling periods up to `t_s` (relative to the start); after a
  /// rail hit the plant stays where it hit.
  void AdvanceTo(double t_s) override;
  void Truth(std::span<TruthValue> out) const override;
  void SetInput(double u, double u_dot) override { command_ = {u, u_dot}; }
  bool rail_hit() const { return plant_.rail_hit(); }

 private:
  pendulum::PendulumPlant plant_;
  pendulum::Command command_;
  double t0_s_ = 0.0;
  std::vector<std::string> channels_{"x", "phi"};
};

}  // namespace derivlab::plant

#pragma once
/// @file
/// Chen's chaotic oscillator (eq. 35) as a plant: channels x1, x2, x3; truth x1 with its first
/// three derivatives (eq. 35, 36 and the next one, analytic), x2 and x3 with their first
/// derivatives (eq. 35). Integration by derivlab::ChenStepper (adaptive Dormand-Prince 5(4)).

#include <string>
#include <vector>

#include "derivlab/chen/chen.h"
#include "derivlab/plant/plant_model.h"

namespace derivlab::plant {

class ChenPlant final : public PlantModel {
 public:
  /// Throws std::invalid_argument for bad parameters.
  explicit ChenPlant(const ChenParams& params);
  std::string_view kind() const override { return "chen"; }
  std::span<const std::string> channels() const override { return channels_; }
  void AdvanceTo(double t_s) override;
  void Truth(std::span<TruthValue> out) const override;

 private:
  ChenStepper stepper_;
  ChenSample sample_;
  std::vector<std::string> channels_{"x1", "x2", "x3"};
};

}  // namespace derivlab::plant

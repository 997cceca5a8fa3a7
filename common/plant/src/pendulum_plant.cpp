#include "derivlab/plant/pendulum_plant.h"

#include <cmath>
#include <cstdio>

namespace derivlab::plant {

PendulumPlantModel::PendulumPlantModel(const pendulum::PlantConfig& config)
    : plant_(config), t0_s_(config.initial.t_s) {}

void PendulumPlantModel::AdvanceTo(double t_s) {
  const double ts = plant_.config().ts_s;
  while (plant_.truth().t_s - t0_s_ + 0.5 * ts <= t_s) {
    if (plant_.Step(command_) != pendulum::StepStatus::kOk) break;
  }
}

void PendulumPlantModel::Truth(std::span<TruthValue> out) const {
  const pendulum::PendulumState& s = plant_.truth();
  out[0].count = 3;
  out[0].d[0] = s.x_m;
  out[0].d[1] = s.v_m_s;
  out[0].d[2] = command_.u_dot_m_s2 * plant_.config().faults.actuator_gain;
  out[1].count = 3;
  out[1].d[0] = s.phi_rad;
  out[1].d[1] = s.omega_rad_s;
  out[1].d[2] = s.alpha_rad_s2;
}

bool PendulumPlantModel::Measure(std::span<double> out) {
  const pendulum::Measurement m = plant_.Measure();  // eq. (39)-(40)
  out[0] = m.x_m;
  out[1] = m.phi_rad;
  return true;
}

std::string PendulumPlantModel::failure() const {
  if (!plant_.rail_hit()) return {};
  char buf[160];
  std::snprintf(buf, sizeof buf, "cart hit the rail at t = %.3f s, x = %.4f m (rail half-length %.3g m)",
                plant_.truth().t_s - t0_s_, plant_.truth().x_m, plant_.config().rail_half_length_m);
  return buf;
}

}  // namespace derivlab::plant

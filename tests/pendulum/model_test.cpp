#include "derivlab/pendulum/model.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace derivlab::pendulum {
namespace {

PlantConfig Quiet() {
  PlantConfig c;
  c.sensors.angle_noise_std_rad = 0.0;
  c.sensors.cart_noise_std_m = 0.0;
  c.initial.phi_rad = std::numbers::pi;
  return c;
}

TEST(PendulumModel, HangingRestIsAnEquilibrium) {
  PendulumPlant plant(Quiet());
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(plant.Step({}), StepStatus::kOk);
  EXPECT_NEAR(plant.truth().phi_rad, std::numbers::pi, 1e-12);
  EXPECT_NEAR(plant.truth().x_m, 0.0, 1e-15);
  EXPECT_NEAR(plant.truth().t_s, 2.0, 1e-9);
}

TEST(PendulumModel, SmallSwingHasTheLinearisedFrequencyAndDamping) {
  // Near hanging: δ'' = −(g·l/(J/m))·δ − d·δ'  → ω_d = sqrt(ω0² − d²/4), decay e^{−d t/2}.
  PlantConfig c = Quiet();
  c.initial.phi_rad = std::numbers::pi + 1e-3;
  PendulumPlant plant(c);
  const PendulumParams p;
  const double w0 = std::sqrt(p.g_m_s2 * p.l_m / p.j_over_m_m2);
  const double wd = std::sqrt(w0 * w0 - p.d_per_s * p.d_per_s / 4);
  const int steps = 5000;
  for (int k = 0; k < steps; ++k) plant.Step({});
  const double t = steps * 1e-3;
  const double expect = 1e-3 * std::exp(-p.d_per_s * t / 2) *
                        (std::cos(wd * t) + p.d_per_s / (2 * wd) * std::sin(wd * t));
  EXPECT_NEAR(plant.truth().phi_rad - std::numbers::pi, expect, 2e-8);
}

TEST(PendulumModel, ActuatorGainScalesTheCartMotion) {
  PlantConfig c = Quiet();
  c.faults.actuator_gain = 0.8;
  PendulumPlant plant(c);
  for (int k = 0; k < 500; ++k) plant.Step({0.2, 0.0});
  EXPECT_NEAR(plant.truth().x_m, 0.8 * 0.2 * 0.5, 1e-12);
  // The velocity ramp within a step: x advances by f_a·(u·Ts + u̇·Ts²/2).
  PendulumPlant p2(Quiet());
  p2.Step({0.0, 1.0});
  EXPECT_NEAR(p2.truth().x_m, 0.5e-6, 1e-15);
  EXPECT_NEAR(p2.truth().v_m_s, 1e-3, 1e-15);
}

TEST(PendulumModel, CartAccelerationTiltsTheHangingPole) {
  // Accelerating to +x pushes a hanging pole's angle: φ'' = −l·a·cos φ/(J/m) = +l·a/(J/m) at φ = π.
  PendulumPlant plant(Quiet());
  plant.Step({0.0, 1.0});
  const PendulumParams p;
  EXPECT_NEAR(plant.truth().alpha_rad_s2, p.l_m / p.j_over_m_m2, 1e-3);
  EXPECT_GT(plant.truth().phi_rad, std::numbers::pi);
}

TEST(PendulumModel, SensorsQuantiseAndCarryTheOffsets) {
  PlantConfig c = Quiet();
  c.initial.x_m = 0.12345678;
  c.faults.x_offset_m = 0.03;
  PendulumPlant plant(c);
  const Measurement m = plant.Measure();
  EXPECT_NEAR(m.x_m, 0.1235 + 0.03, 1e-12);
  const double q = 2 * std::numbers::pi / 4096;
  EXPECT_NEAR(std::remainder(m.phi_rad, q), 0.0, 1e-12);
  EXPECT_NEAR(m.phi_rad, std::numbers::pi, q / 2);
  PlantConfig c2 = Quiet();
  c2.faults.phi_offset_rad = 0.02;
  PendulumPlant p2(c2);
  EXPECT_NEAR(p2.Measure().phi_rad, std::numbers::pi + 0.02, q / 2 + 1e-12);
}

TEST(PendulumModel, NoiseIsSeededAndHasTheConfiguredVariance) {
  PlantConfig c;
  c.sensors.seed = 42;
  c.sensors.cart_resolution_m = 0.0;
  c.sensors.cart_noise_std_m = 1e-3;
  PendulumPlant a(c), b(c);
  double s2 = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const Measurement ma = a.Measure(), mb = b.Measure();
    ASSERT_EQ(ma.x_m, mb.x_m);
    s2 += ma.x_m * ma.x_m;
  }
  EXPECT_NEAR(std::sqrt(s2 / n), 1e-3, 3e-5);
  EXPECT_NEAR(c.sensors.angle_noise_var_rad2(),
              1e-6 + std::pow(2 * std::numbers::pi / 4096, 2) / 12, 1e-15);
}

TEST(PendulumModel, RailHitStopsTheExperiment) {
  PlantConfig c = Quiet();
  c.initial.x_m = 0.79;
  PendulumPlant plant(c);
  StepStatus st = StepStatus::kOk;
  int k = 0;
  for (; k < 1000 && st == StepStatus::kOk; ++k) st = plant.Step({0.5, 0.0});
  EXPECT_EQ(st, StepStatus::kRailHit);
  EXPECT_TRUE(plant.rail_hit());
  EXPECT_EQ(plant.Step({0.5, 0.0}), StepStatus::kStopped);
  EXPECT_LT(k, 25);
}

TEST(PendulumModel, NonFiniteCommandIsCountedNotApplied) {
  PendulumPlant plant(Quiet());
  EXPECT_EQ(plant.Step({std::nan(""), 1.0}), StepStatus::kOk);
  EXPECT_EQ(plant.bad_commands(), 1u);
  EXPECT_EQ(plant.truth().x_m, 0.0);
}

TEST(PendulumModel, FaultsParseAndRejectBadText) {
  EXPECT_EQ(PendulumFaults::Parse("none").kind(), FaultKind::kNone);
  EXPECT_DOUBLE_EQ(PendulumFaults::Parse("actuator:0.8").actuator_gain, 0.8);
  EXPECT_DOUBLE_EQ(PendulumFaults::Parse("x-offset:-0.05").x_offset_m, -0.05);
  EXPECT_DOUBLE_EQ(PendulumFaults::Parse("phi-offset:0.02").phi_offset_rad, 0.02);
  EXPECT_THROW(PendulumFaults::Parse("actuator:abc"), std::invalid_argument);
  EXPECT_THROW(PendulumFaults::Parse("actuator:-1"), std::invalid_argument);
  EXPECT_THROW(PendulumFaults::Parse("wheel:1"), std::invalid_argument);
  try {
    PendulumFaults::Parse("bogus");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos);
  }
  PendulumFaults two;
  two.actuator_gain = 0.9;
  two.x_offset_m = 0.01;
  EXPECT_THROW(two.Validate(), std::invalid_argument);
}

TEST(PendulumModel, BadConfigNamesTheField) {
  PlantConfig c;
  c.rail_half_length_m = -1;
  try {
    PendulumPlant p(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rail_half_length_m"), std::string::npos);
  }
  PlantConfig c2;
  c2.initial.x_m = 0.9;
  EXPECT_THROW(PendulumPlant{c2}, std::invalid_argument);
}

TEST(PendulumModel, WrapAngle) {
  EXPECT_NEAR(WrapAngle(2 * std::numbers::pi + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(WrapAngle(-0.1), -0.1, 1e-12);
  EXPECT_NEAR(WrapAngle(3 * std::numbers::pi), std::numbers::pi, 1e-12);
}

}  // namespace
}  // namespace derivlab::pendulum

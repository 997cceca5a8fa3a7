#include "derivlab/pendulum/trajectory.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace derivlab::pendulum {
namespace {

/// Runs the plant open loop on the trajectory's discretised commands; returns the final state.
PendulumState Replay(const Trajectory& tr, const TrajectorySpec& spec) {
  PlantConfig c;
  c.initial.t_s = spec.t0_s;
  c.initial.x_m = spec.x_start_m;
  c.initial.phi_rad = spec.phi_start_rad;
  PendulumPlant plant(c);
  const int n = static_cast<int>(std::lround(spec.duration_s / 1e-3));
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(plant.Step(tr.CommandAt(spec.t0_s + k * 1e-3, 1e-3)), StepStatus::kOk);
  }
  return plant.truth();
}

TEST(Trajectory, SideStepEndsAtHangingRestAtTheTarget) {
  const TrajectorySpec spec = SideStepSpec();
  const Trajectory tr = DesignTrajectory(PendulumParams{}, spec);
  EXPECT_TRUE(tr.report().converged);
  EXPECT_LT(tr.report().boundary_error, 1e-8);
  EXPECT_NEAR(tr.X(-2.0), 0.6, 1e-12);
  EXPECT_NEAR(tr.X(0.0), -0.15, 1e-12);
  EXPECT_NEAR(tr.V(-2.0), 0.0, 1e-12);
  EXPECT_NEAR(tr.V(0.0), 0.0, 1e-12);
  EXPECT_NEAR(tr.A(0.0), 0.0, 1e-12);
  EXPECT_NEAR(tr.Phi(0.0), std::numbers::pi, 1e-8);
  EXPECT_NEAR(tr.Omega(0.0), 0.0, 1e-8);
  EXPECT_GT(tr.report().peak_omega_rad_s, 0.1);  // the pole does swing in between
  // The plant, driven by the discretised commands, follows: pole at rest at the end.
  const PendulumState s = Replay(tr, spec);
  EXPECT_NEAR(s.x_m, -0.15, 1e-9);
  EXPECT_NEAR(s.phi_rad, std::numbers::pi, 1e-4);
  EXPECT_NEAR(s.omega_rad_s, 0.0, 1e-3);
  // The nominal angle equals eq. (37) under the design's acceleration.
  EXPECT_NEAR(tr.Alpha(-1.0), PoleAcceleration(PendulumParams{}, tr.Phi(-1.0), tr.Omega(-1.0), tr.A(-1.0)),
              1e-9);
}

TEST(Trajectory, SwingUpReachesUprightRestInsideTheRail) {
  const TrajectorySpec spec = SwingUpSpec();
  const Trajectory tr = DesignTrajectory(PendulumParams{}, spec);
  const DesignReport& r = tr.report();
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.boundary_error, 1e-8);
  EXPECT_GE(r.x_min_m, -0.7);
  EXPECT_LE(r.x_max_m, 0.7);
  EXPECT_NEAR(std::remainder(tr.Phi(tr.end_s()), 2 * std::numbers::pi), 0.0, 1e-8);
  EXPECT_NEAR(tr.Omega(tr.end_s()), 0.0, 1e-7);
  EXPECT_NEAR(tr.V(tr.end_s()), 0.0, 1e-12);
  EXPECT_NEAR(tr.X(0.0), -0.15, 1e-12);
  const PendulumState s = Replay(tr, spec);
  // Open loop near the unstable upright: the discretisation error is amplified but stays small.
  EXPECT_NEAR(std::remainder(s.phi_rad, 2 * std::numbers::pi), 0.0, 5e-3);
  EXPECT_NEAR(s.omega_rad_s, 0.0, 2e-2);
  EXPECT_FALSE(r.Summary("swing-up").empty());
}

TEST(Trajectory, RefusesADesignThatLeavesTheRail) {
  TrajectorySpec spec = SwingUpSpec();
  spec.accel_weight = 0.1;  // cheap accelerations: the cart must travel far
  try {
    DesignTrajectory(PendulumParams{}, spec);
    FAIL() << "expected a refusal";
  } catch (const DesignError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("swing-up"), std::string::npos) << m;
  }
}

TEST(Trajectory, RefusesWhenNewtonCannotConverge) {
  TrajectorySpec spec = SwingUpSpec();
  spec.continuation_steps = 1;  // no homotopy: straight from the hanging guess
  spec.max_iterations = 3;
  try {
    DesignTrajectory(PendulumParams{}, spec);
    FAIL() << "expected a refusal";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
  }
}

TEST(Trajectory, BadSpecNamesTheField) {
  TrajectorySpec spec = SideStepSpec();
  spec.duration_s = -1.0;
  try {
    DesignTrajectory(PendulumParams{}, spec);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("duration_s"), std::string::npos);
  }
  spec = SideStepSpec();
  spec.x_start_m = 0.75;  // inside the rail, outside its margin
  EXPECT_THROW(DesignTrajectory(PendulumParams{}, spec), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::pendulum

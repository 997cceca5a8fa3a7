#include "derivlab/pendulum/scenario.h"

#include <cmath>
#include <ostream>

#include <gtest/gtest.h>

namespace derivlab::pendulum {
namespace {

const LabDesigns& Designs() {
  static const LabDesigns d = DesignLab(PendulumParams{});
  return d;
}

struct Case {
  const char* fault;
  FaultKind expect;
  double size;  // the true f_a, f_x or f_φ
};

// Shown in test listings as the fault, not as the struct's bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.fault; }

class ScenarioFaults : public ::testing::TestWithParam<Case> {};

TEST_P(ScenarioFaults, IsolatesEstimatesAndSwingsUpWithCompensation) {
  const Case c = GetParam();
  ScenarioConfig cfg = ScenarioConfig::Default();
  cfg.plant.faults = PendulumFaults::Parse(c.fault);
  cfg.plant.sensors.seed = 11;
  const ScenarioResult r = RunScenario(cfg, Designs());
  ASSERT_TRUE(r.report_received);
  EXPECT_EQ(r.report.kind, c.expect) << r.report.reason;
  if (c.expect != FaultKind::kNone) {
    EXPECT_NEAR(r.report.estimate, c.size, 0.1 * std::abs(c.expect == FaultKind::kActuator ? 1 - c.size : c.size))
        << "size within 10 % of the fault";
  }
  EXPECT_TRUE(r.success) << r.outcome;
  EXPECT_LT(r.max_abs_angle_last_s_rad, 0.05);
  EXPECT_FALSE(r.rail_hit);
  EXPECT_GT(r.cart_min_m, -0.8);
  EXPECT_LT(r.cart_max_m, 0.8);
}

INSTANTIATE_TEST_SUITE_P(
    AllFaults, ScenarioFaults,
    ::testing::Values(Case{"none", FaultKind::kNone, 0.0},
                      Case{"actuator:0.8", FaultKind::kActuator, 0.8},
                      Case{"actuator:0.9", FaultKind::kActuator, 0.9},
                      Case{"x-offset:0.03", FaultKind::kXOffset, 0.03},
                      Case{"x-offset:-0.05", FaultKind::kXOffset, -0.05},
                      Case{"phi-offset:0.02", FaultKind::kPhiOffset, 0.02},
                      Case{"phi-offset:-0.04", FaultKind::kPhiOffset, -0.04}),
    [](const auto& info) {
      std::string n = info.param.fault;
      for (char& ch : n)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      return n;
    });

TEST(Scenario, ActuatorLossWithoutCompensationFails) {
  ScenarioConfig cfg = ScenarioConfig::Default();
  cfg.plant.faults = PendulumFaults::Parse("actuator:0.8");
  cfg.controller.compensate = false;
  const ScenarioResult r = RunScenario(cfg, Designs());
  EXPECT_EQ(r.report.kind, FaultKind::kActuator);  // found, but not acted upon
  EXPECT_FALSE(r.success) << r.outcome;
}

TEST(Scenario, AngleOffsetWithoutCompensationDegrades) {
  ScenarioConfig cfg = ScenarioConfig::Default();
  cfg.plant.faults = PendulumFaults::Parse("phi-offset:0.04");
  const ScenarioResult with = RunScenario(cfg, Designs());
  cfg.controller.compensate = false;
  const ScenarioResult without = RunScenario(cfg, Designs());
  // Without compensation the LQR balances φ_m = 0, i.e. the cart settles off by K_φ/K_x·f_φ.
  EXPECT_GT(with.cart_min_m - without.cart_min_m, 0.1);
}

TEST(Scenario, NoReportByTheDeadlineHoldsTheCart) {
  ScenarioConfig cfg = ScenarioConfig::Default();
  cfg.deliver_report = false;
  const ScenarioResult r = RunScenario(cfg, Designs());
  EXPECT_FALSE(r.report_received);
  EXPECT_EQ(r.final_phase, Phase::kHold);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.outcome.find("deadline"), std::string::npos) << r.outcome;
  // Still hanging, cart where the side-step left it.
  EXPECT_NEAR(std::abs(r.final_angle_rad), 3.14159, 0.05);
  EXPECT_NEAR(r.x_m_true.back(), -0.15, 1e-3);
}

TEST(Scenario, LostVelocitySourceSwitchesToTheBackupOrStopsSafely) {
  ScenarioConfig cfg = ScenarioConfig::Default();
  cfg.primary_lost_at_s = 3.0;
  VelocityVariant backup;
  backup.name = "slow";
  backup.stream = estimator::StreamConfig{2, 80, 1e-3, estimator::EvalPoint::End()};
  cfg.backup = backup;
  const ScenarioResult r = RunScenario(cfg, Designs());
  EXPECT_TRUE(r.success) << r.outcome;
  EXPECT_EQ(r.velocity_source, "slow");
  cfg.backup.reset();
  const ScenarioResult s = RunScenario(cfg, Designs());
  EXPECT_FALSE(s.success);
  EXPECT_EQ(s.final_phase, Phase::kSafeStop);
  EXPECT_FALSE(s.rail_hit) << s.outcome;
}

TEST(Scenario, AppendTraceAddsOneStepToEveryTraceWithTheNominalPhiDdotOfTheSideStep) {
  ScenarioResult r;
  const double t_side = Designs().side_step.end_s() - 0.5;
  AppendTrace(r, {t_side, 0.1, 3.0, 0.11, 3.01, 0.2, -1.5, Phase::kSideStep}, Designs());
  AppendTrace(r, {Designs().side_step.end_s() + 0.5, 0.2, 3.1, 0.21, 3.11, 0.3, 2.5, Phase::kSwingUp}, Designs());
  for (const auto* v : {&r.t_s, &r.x_m_true, &r.phi_true, &r.x_meas, &r.phi_meas, &r.u_cmd, &r.alpha_true,
                        &r.alpha_star}) {
    ASSERT_EQ(v->size(), 2u);
  }
  ASSERT_EQ(r.phase.size(), 2u);
  EXPECT_EQ(r.x_meas[0], 0.11);
  EXPECT_EQ(r.phi_meas[1], 3.11);
  EXPECT_EQ(r.u_cmd[1], 0.3);
  EXPECT_EQ(r.alpha_true[0], -1.5);
  EXPECT_EQ(r.alpha_star[0], Designs().side_step.Alpha(t_side));
  EXPECT_EQ(r.alpha_star[1], 0.0);  // after the side-step
  EXPECT_EQ(r.phase[1], static_cast<int>(Phase::kSwingUp));
}

TEST(Scenario, IsDeterministicForASeed) {
  ScenarioConfig cfg = ScenarioConfig::Default();
  cfg.plant.sensors.seed = 5;
  const ScenarioResult a = RunScenario(cfg, Designs());
  const ScenarioResult b = RunScenario(cfg, Designs());
  ASSERT_EQ(a.phi_true.size(), b.phi_true.size());
  EXPECT_EQ(a.phi_true.back(), b.phi_true.back());
  EXPECT_EQ(a.report.r2.var, b.report.r2.var);
}

}  // namespace
}  // namespace derivlab::pendulum

namespace derivlab::pendulum {
namespace {

TEST(Scenario, DelayedVelocityFeedbackDegradesTheClosedLoop) {
  // The same window T = 0.2 s for the LQR's velocities: M = j = 1 is late by T/2 = 0.1 s,
  // M = j + 1 = 2 is not (Section III). After a tap on the pole the delayed loop does worse.
  for (std::uint64_t seed : {1u, 2u}) {
    ScenarioConfig cfg = ScenarioConfig::Default();
    cfg.plant.sensors.seed = seed;
    cfg.kick_at_s = 3.1;
    cfg.kick_omega_rad_s = 1.0;
    cfg.velocity.stream = estimator::StreamConfig{2, 200, 1e-3, estimator::EvalPoint::End()};
    const ScenarioResult m2 = RunScenario(cfg, Designs());
    cfg.velocity.stream = estimator::StreamConfig{1, 200, 1e-3, estimator::EvalPoint::End()};
    const ScenarioResult m1 = RunScenario(cfg, Designs());
    EXPECT_TRUE(m2.success) << m2.outcome;
    EXPECT_TRUE(!m1.success || m1.max_abs_angle_stabilise_rad > 1.2 * m2.max_abs_angle_stabilise_rad)
        << m1.outcome << " " << m1.max_abs_angle_stabilise_rad << " vs " << m2.max_abs_angle_stabilise_rad;
  }
}

}  // namespace
}  // namespace derivlab::pendulum

// ScoreRun: the one scoring of a pendulum run, in-process or distributed.
#include "derivlab/pendulum/score.h"

#include <cmath>

#include <gtest/gtest.h>

namespace derivlab::pendulum {
namespace {

const LabDesigns& Designs() {
  static const LabDesigns d = DesignLab(PendulumParams{});
  return d;
}

// A run whose true angle is `phi_rad` from the LQR's start to the end, cart at x_ref.
ScenarioResult Upright(const ScenarioConfig& cfg, double phi_rad, double x_ref) {
  ScenarioResult r;
  const double lqr = Designs().swing_up.end_s();
  const double end = ScenarioEnd_s(cfg, Designs());
  for (double t = lqr - 0.5; t <= end + 1e-9; t += 1e-3) {
    r.t_s.push_back(t);
    r.phi_true.push_back(t >= lqr ? phi_rad : 1.0);
    r.x_m_true.push_back(x_ref);
  }
  return r;
}

TEST(ScoreRun, SuccessWhenTheAngleStaysBelowTheThresholdOverTheLastWindow) {
  const ScenarioConfig cfg = ScenarioConfig::Default();
  ScenarioResult r = Upright(cfg, 0.01, 0.2);
  ScoreRun(cfg, Designs(), 0.2, "", r);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.outcome, "success");
  EXPECT_DOUBLE_EQ(r.max_abs_angle_last_s_rad, 0.01);
  EXPECT_NEAR(r.rms_angle_last_s_rad, 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(r.rms_cart_stabilise_m, 0.0);
  EXPECT_LT(r.settle_time_s, 1.5e-3) << "below the threshold from the LQR's first step";
  EXPECT_TRUE(std::isnan(r.kick_recovery_s)) << "no tap";
}

TEST(ScoreRun, TheThresholdsComeFromTheConfig) {
  ScenarioConfig cfg = ScenarioConfig::Default();
  cfg.success_angle_rad = 0.005;
  cfg.success_window_s = 1.0;
  ScenarioResult r = Upright(cfg, 0.01, 0.0);
  ScoreRun(cfg, Designs(), 0.0, "", r);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.outcome, "failure: |phi| reached 0.01 rad in the last 1 s");
  EXPECT_TRUE(std::isnan(r.settle_time_s));
}

TEST(ScoreRun, AnEarlierFailureIsTheOutcomeButTheFiguresAreStillScored) {
  const ScenarioConfig cfg = ScenarioConfig::Default();
  ScenarioResult r = Upright(cfg, 0.01, 0.3);
  ScoreRun(cfg, Designs(), 0.2, "failure: the cart hit the rail", r);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.outcome, "failure: the cart hit the rail");
  EXPECT_NEAR(r.rms_cart_stabilise_m, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(r.max_abs_angle_stabilise_rad, 0.01);
}

TEST(ScoreRun, ARunThatEndedBeforeTheLastWindowHasNoFiguresForIt) {
  const ScenarioConfig cfg = ScenarioConfig::Default();
  ScenarioResult r;
  r.t_s = {-2.0, -1.999};
  r.phi_true = {M_PI, M_PI};
  r.x_m_true = {0.6, 0.6};
  ScoreRun(cfg, Designs(), 0.0, "failure: stopped early", r);
  EXPECT_TRUE(std::isnan(r.max_abs_angle_last_s_rad));
  EXPECT_TRUE(std::isnan(r.rms_angle_last_s_rad));
  EXPECT_DOUBLE_EQ(r.rms_cart_stabilise_m, 0.0);
}

}  // namespace
}  // namespace derivlab::pendulum

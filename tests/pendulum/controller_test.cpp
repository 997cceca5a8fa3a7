// derivlab/pendulum/controller.h: the experiment's sequence (side-step, fault report by t = 0,
// swing-up, LQR) and the compensation of the isolated fault, Section V-B: u -> u/f̂_a,
// x_m -> x_m - f̂_x, φ_m -> φ_m - f̂_φ.
#include "derivlab/pendulum/controller.h"
#include "derivlab/pendulum/lqr.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace derivlab::pendulum {
namespace {

constexpr double kTs = 1e-3;

const Trajectory& Side() {
  static const Trajectory tr = DesignTrajectory(PendulumParams{}, SideStepSpec());
  return tr;
}
const Trajectory& Up() {
  static const Trajectory tr = DesignTrajectory(PendulumParams{}, SwingUpSpec());
  return tr;
}

PendulumController Make(bool compensate = true) {
  ControllerConfig c;
  c.compensate = compensate;
  c.ts_s = kTs;
  return PendulumController(PendulumParams{}, Side(), Up(), c);
}

FaultReport Report(FaultKind kind, double estimate) {
  FaultReport r;
  r.valid = true;
  r.kind = kind;
  r.estimate = estimate;
  r.reason = "test";
  return r;
}

// The input of step k on the nominal trajectory (no noise, perfect estimates).
ControlInput Nominal(double t) {
  const Trajectory& tr = t < 0 ? Side() : Up();
  ControlInput in;
  in.t_s = t;
  in.x_m = tr.X(t);
  in.phi_m = tr.Phi(t);
  in.xdot_hat = tr.V(t);
  in.phidot_hat = tr.Omega(t);
  return in;
}

double T(int k) { return k * kTs; }  // step k's time; k < 0 during the side-step

bool Contains(const std::vector<std::string>& events, const std::string& what) {
  for (const auto& e : events)
    if (e.find(what) != std::string::npos) return true;
  return false;
}

TEST(PendulumController, ThePhasesComeInOrderAtTheirTimes) {
  PendulumController c = Make();
  std::vector<std::pair<Phase, double>> changes{{c.phase(), T(-2000)}};
  for (int k = -2000; k <= 2300; ++k) {
    if (k == -300) c.OnFaultReport(Report(FaultKind::kNone, 0.0), T(k));
    c.Step(Nominal(T(k)));
    if (c.phase() != changes.back().first) changes.emplace_back(c.phase(), T(k));
  }
  ASSERT_EQ(changes.size(), 3u);
  EXPECT_EQ(changes[0].first, Phase::kSideStep);
  EXPECT_EQ(changes[1].first, Phase::kSwingUp);
  EXPECT_NEAR(changes[1].second, Up().t0_s(), 1e-12);
  EXPECT_EQ(changes[2].first, Phase::kStabilise);
  EXPECT_NEAR(changes[2].second, Up().end_s(), 1e-9);
  ASSERT_EQ(c.events().size(), 3u);
  EXPECT_EQ(c.events()[0], "t=-0.300 fault report: none (compensating)");
  EXPECT_EQ(c.events()[1], "t=+0.000 swing-up");
  EXPECT_EQ(c.events()[2].rfind("t=+2.100 stabilise", 0), 0u) << c.events()[2];
  EXPECT_TRUE(c.report_received());
  EXPECT_EQ(c.stop_reason(), "");
}

TEST(PendulumController, TheFeedforwardIsTheTrajectorysCommandWithoutAFault) {
  PendulumController c = Make();
  for (int k : {-2000, -1000, -301}) {
    const Command u = c.Step(Nominal(T(k)));
    const Command want = Side().CommandAt(T(k), kTs);
    EXPECT_DOUBLE_EQ(u.u_m_s, want.u_m_s) << k;
    EXPECT_DOUBLE_EQ(u.u_dot_m_s2, want.u_dot_m_s2) << k;
  }
  c.OnFaultReport(Report(FaultKind::kNone, 0.0), T(-300));
  for (int k : {0, 700, 1400}) {
    const Command u = c.Step(Nominal(T(k)));
    const Command want = Up().CommandAt(T(k), kTs);
    EXPECT_DOUBLE_EQ(u.u_m_s, want.u_m_s) << k;
    EXPECT_DOUBLE_EQ(u.u_dot_m_s2, want.u_dot_m_s2) << k;
  }
}

TEST(PendulumController, AnActuatorFaultScalesTheCommandBy1OverFa) {
  PendulumController on = Make(true), off = Make(false);
  const double fa = 0.8;
  on.OnFaultReport(Report(FaultKind::kActuator, fa), T(-300));
  off.OnFaultReport(Report(FaultKind::kActuator, fa), T(-300));
  EXPECT_TRUE(Contains(on.events(), "fault report: actuator 0.8 (compensating)"));
  EXPECT_TRUE(Contains(off.events(), "(compensation off)"));
  // The rest of the side-step and the swing-up: u/f̂_a and u̇/f̂_a.
  for (int k : {-200, 0, 500, 1500}) {
    const Command a = on.Step(Nominal(T(k)));
    const Command b = off.Step(Nominal(T(k)));
    const Command want = (k < 0 ? Side() : Up()).CommandAt(T(k), kTs);
    EXPECT_DOUBLE_EQ(b.u_m_s, want.u_m_s) << k;
    EXPECT_NEAR(a.u_m_s, want.u_m_s / fa, 1e-15) << k;
    EXPECT_NEAR(a.u_dot_m_s2, want.u_dot_m_s2 / fa, 1e-15) << k;
  }
  ASSERT_TRUE(std::abs(Up().CommandAt(T(500), kTs).u_m_s) > 1e-3);  // the check above means something
  // Stabilising: the LQR's acceleration divided by f̂_a.
  for (int k = 1501; k <= 2100; ++k) {
    on.Step(Nominal(T(k)));
    off.Step(Nominal(T(k)));
  }
  ASSERT_EQ(on.phase(), Phase::kStabilise);
  ControlInput in = Nominal(T(2101));
  in.phi_m += 0.02;  // a tilt the LQR corrects
  const Command a = on.Step(in);
  const Command b = off.Step(in);
  EXPECT_NE(b.u_dot_m_s2, 0.0);
  EXPECT_NEAR(a.u_dot_m_s2, b.u_dot_m_s2 / fa, 1e-9 * std::abs(b.u_dot_m_s2));
}

// Runs to the first stabilising step with the given report and returns the controller.
PendulumController ToStabilise(const FaultReport& report, double x_offset_m, double phi_offset_rad) {
  PendulumController c = Make();
  c.OnFaultReport(report, T(-300));
  for (int k = -300; k <= 2100; ++k) {
    ControlInput in = Nominal(T(k));
    in.x_m += x_offset_m;
    in.phi_m += phi_offset_rad;
    c.Step(in);
  }
  EXPECT_EQ(c.phase(), Phase::kStabilise);
  return c;
}

TEST(PendulumController, SensorOffsetsAreSubtractedFromTheMeasurements) {
  // A cart sensor reading 5 cm too far: with f̂_x the held position is the design's end, and
  // the upright pole at rest needs no correction.
  PendulumController cx = ToStabilise(Report(FaultKind::kXOffset, 0.05), 0.05, 0.0);
  EXPECT_NEAR(cx.x_ref_m(), Up().X(Up().end_s()), 1e-12);
  ControlInput at_rest = Nominal(T(2101));
  at_rest.x_m = cx.x_ref_m() + 0.05;
  at_rest.phi_m = Up().Phi(Up().end_s());
  at_rest.xdot_hat = at_rest.phidot_hat = 0.0;
  EXPECT_NEAR(cx.Step(at_rest).u_dot_m_s2, 0.0, 1e-9);
  // An angle sensor 0.02 rad off: the same upright pole at rest, read with the offset, is left
  // alone after compensation ...
  PendulumController cp = ToStabilise(Report(FaultKind::kPhiOffset, 0.02), 0.0, 0.02);
  ControlInput tilted_reading = at_rest;
  tilted_reading.x_m = cp.x_ref_m();
  tilted_reading.phi_m = Up().Phi(Up().end_s()) + 0.02;
  EXPECT_NEAR(cp.Step(tilted_reading).u_dot_m_s2, 0.0, 1e-9);
  // ... and pushed against without it.
  PendulumController none = ToStabilise(Report(FaultKind::kNone, 0.0), 0.0, 0.0);
  tilted_reading.x_m = none.x_ref_m();
  EXPECT_GT(std::abs(none.Step(tilted_reading).u_dot_m_s2), 0.1);
}

TEST(PendulumController, NoValidReportByTimeZeroHoldsTheCartStill) {
  PendulumController c = Make();
  FaultReport bad = Report(FaultKind::kActuator, 0.8);
  bad.valid = false;
  bad.reason = "too many missing samples";
  c.OnFaultReport(bad, T(-300));
  EXPECT_FALSE(c.report_received());
  EXPECT_TRUE(Contains(c.events(), "invalid fault report ignored: too many missing samples"));
  Command last;
  for (int k = -300; k <= 100; ++k) last = c.Step(Nominal(T(k)));
  EXPECT_EQ(c.phase(), Phase::kHold);
  EXPECT_EQ(c.stop_reason(), "no valid fault report by the deadline t = 0: holding the cart still");
  EXPECT_EQ(last.u_m_s, 0.0);
  EXPECT_EQ(last.u_dot_m_s2, 0.0);
  // A report after the deadline changes nothing.
  c.OnFaultReport(Report(FaultKind::kNone, 0.0), T(101));
  EXPECT_FALSE(c.report_received());
  EXPECT_TRUE(Contains(c.events(), "late fault report ignored"));
  EXPECT_EQ(c.phase(), Phase::kHold);
}

TEST(PendulumController, OnlyTheFirstReportCounts) {
  PendulumController c = Make();
  c.OnFaultReport(Report(FaultKind::kActuator, 0.8), T(-300));
  c.OnFaultReport(Report(FaultKind::kXOffset, 0.1), T(-200));
  EXPECT_EQ(c.report().kind, FaultKind::kActuator);
  EXPECT_EQ(c.events().size(), 1u);
}

TEST(PendulumController, LostEstimatesWhileStabilisingStopTheCartWithinTheDeceleration) {
  PendulumController c = ToStabilise(Report(FaultKind::kNone, 0.0), 0.0, 0.0);
  // Give the cart some speed first.
  ControlInput in = Nominal(T(2101));
  in.phi_m += 0.05;
  for (int k = 2101; k < 2150; ++k) {
    in.t_s = T(k);
    c.Step(in);
  }
  in.estimates_ok = false;
  in.t_s = T(2150);
  Command u = c.Step(in);
  EXPECT_EQ(c.phase(), Phase::kSafeStop);
  EXPECT_EQ(c.stop_reason(), "velocity estimates unavailable during stabilisation");
  const double decel = ControllerConfig{}.safe_stop_decel_m_s2;
  ASSERT_GT(std::abs(u.u_m_s), 1e-3) << "the cart was not moving: the stop shows nothing";
  int steps = 0;
  while (u.u_m_s != 0.0 && steps < 10000) {
    EXPECT_LE(std::abs(u.u_dot_m_s2), decel + 1e-12);
    const double before = u.u_m_s;
    u = c.Step(in);
    EXPECT_LE(std::abs(u.u_m_s), std::abs(before) + 1e-15);  // never faster
    ++steps;
  }
  EXPECT_EQ(u.u_m_s, 0.0);
  EXPECT_EQ(c.Step(in).u_dot_m_s2, 0.0);  // and it stays stopped
}

TEST(PendulumController, ASafeStopEndsTheSwingUp) {
  PendulumController c = Make();
  c.OnFaultReport(Report(FaultKind::kNone, 0.0), T(-300));
  for (int k = -300; k <= 500; ++k) c.Step(Nominal(T(k)));
  ASSERT_EQ(c.phase(), Phase::kSwingUp);
  c.SafeStop("rail hit", T(500));
  c.SafeStop("again", T(501));  // the first reason stays
  EXPECT_EQ(c.phase(), Phase::kSafeStop);
  EXPECT_EQ(c.stop_reason(), "rail hit");
  for (int k = 501; k <= 2500; ++k) c.Step(Nominal(T(k)));
  EXPECT_EQ(c.phase(), Phase::kSafeStop);  // no stabilise after the swing-up's end
  EXPECT_TRUE(Contains(c.events(), "safe stop: rail hit"));
}

TEST(ControllerConfig, BadValuesAreRefusedNamingFieldAndValue) {
  ControllerConfig c;
  c.ts_s = 0.0;
  try {
    c.Validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "controller: ts_s 0 must be > 0");
  }
  c = ControllerConfig{};
  c.safe_stop_decel_m_s2 = -1.0;
  EXPECT_THROW(PendulumController(PendulumParams{}, Side(), Up(), c), std::invalid_argument);
}

TEST(Phase, EveryPhaseHasItsWord) {
  EXPECT_STREQ(ToString(Phase::kSideStep), "side-step");
  EXPECT_STREQ(ToString(Phase::kSwingUp), "swing-up");
  EXPECT_STREQ(ToString(Phase::kStabilise), "stabilise");
  EXPECT_STREQ(ToString(Phase::kHold), "hold");
  EXPECT_STREQ(ToString(Phase::kSafeStop), "safe-stop");
}

// Plan(): what a free-running plant applies while the next commands are late.
TEST(PendulumController, ThePlanOfTheOpenLoopPhasesIsWhatStepWillReturn) {
  // Side-step into the swing-up (the report is in) and the swing-up: every planned entry is the
  // command the controller then returns for that step, compensation included.
  PendulumController c = Make();
  c.OnFaultReport(Report(FaultKind::kActuator, 0.8), T(-400));
  std::vector<Command> plan(256);
  for (int k = -2000; k <= -100; ++k) c.Step(Nominal(T(k)));
  ASSERT_EQ(c.Plan(plan), plan.size());
  for (int i = 1; i < 256; ++i) {
    const Command u = c.Step(Nominal(T(-100 + i)));
    EXPECT_NEAR(plan[i].u_m_s, u.u_m_s, 1e-9) << i;  // t = t_last + i·Ts vs k·Ts: rounding
    EXPECT_NEAR(plan[i].u_dot_m_s2, u.u_dot_m_s2, 1e-6) << i;
  }
  EXPECT_EQ(c.phase(), Phase::kSwingUp);
  EXPECT_NEAR(plan[200].u_m_s, Up().CommandAt(T(100), kTs).u_m_s / 0.8, 1e-12);
  // Planning changes nothing: a twin that never planned returns the same commands.
  PendulumController twin = Make();
  twin.OnFaultReport(Report(FaultKind::kActuator, 0.8), T(-400));
  for (int k = -2000; k < 156; ++k) twin.Step(Nominal(T(k)));
  const Command a = c.Step(Nominal(T(156)));
  const Command b = twin.Step(Nominal(T(156)));
  EXPECT_EQ(a.u_m_s, b.u_m_s);
  EXPECT_EQ(a.u_dot_m_s2, b.u_dot_m_s2);
}

TEST(PendulumController, WithoutAReportThePlanHoldsTheCartFromTZeroOn) {
  PendulumController c = Make();
  for (int k = -2000; k <= -50; ++k) c.Step(Nominal(T(k)));
  std::vector<Command> plan(256);
  ASSERT_EQ(c.Plan(plan), plan.size());
  // Up to t = 0 the side-step's feed-forward; from t = 0 on a deceleration to rest, as Step()
  // will do when no report came (the side-step ends at rest, so the hold commands 0).
  EXPECT_DOUBLE_EQ(plan[10].u_m_s, Side().CommandAt(T(-40), kTs).u_m_s);
  for (int i = 1; i < 256; ++i) {
    const Command u = c.Step(Nominal(T(-50 + i)));
    EXPECT_NEAR(plan[i].u_m_s, u.u_m_s, 1e-9) << i;  // t = t_last + i·Ts vs k·Ts: rounding
    EXPECT_NEAR(plan[i].u_dot_m_s2, u.u_dot_m_s2, 1e-6) << i;
  }
  EXPECT_EQ(c.phase(), Phase::kHold);
}

TEST(PendulumController, TheStabilisationPlansTheLqrPredictionForFeedbackPlanSteps) {
  ControllerConfig cfg;
  cfg.ts_s = kTs;
  cfg.feedback_plan_steps = 40;
  PendulumController c(PendulumParams{}, Side(), Up(), cfg);
  c.OnFaultReport(Report(FaultKind::kNone, 0.0), T(-400));
  for (int k = -2000; k <= 2200; ++k) c.Step(Nominal(T(k)));
  ASSERT_EQ(c.phase(), Phase::kStabilise);
  // Tilted by 0.02 rad at rest: the plan is the closed loop of the linear model from there.
  ControlInput in = Nominal(T(2201));
  in.phi_m = 0.02;
  in.phidot_hat = 0.0;
  in.xdot_hat = 0.0;
  in.x_m = c.x_ref_m();
  const Command first = c.Step(in);
  std::vector<Command> plan(256);
  ASSERT_EQ(c.Plan(plan), 41u);  // the command itself and 40 predicted steps
  EXPECT_EQ(plan[0].u_dot_m_s2, first.u_dot_m_s2);
  // Integrate the linear upright model under the planned accelerations: the prediction is the
  // LQR's, so its state is the one the plan's next acceleration answers: a_i = -K s_i.
  const LinearModel m = UprightModel(PendulumParams{});
  Eigen::Vector4d s(0.0, 0.0, 0.02, 0.0);
  for (int i = 0; i < 40; ++i) {
    EXPECT_NEAR(plan[i].u_dot_m_s2, -c.gain().dot(s), 1e-3 * std::abs(first.u_dot_m_s2)) << i;
    EXPECT_NEAR(plan[i + 1].u_m_s, plan[i].u_m_s + plan[i].u_dot_m_s2 * kTs, 1e-12) << i;
    for (int sub = 0; sub < 100; ++sub) s += (m.a * s + m.b * plan[i].u_dot_m_s2) * (kTs / 100);  // Euler, 10 us
  }
  // Before any Step() there is no plan.
  PendulumController fresh = Make();
  EXPECT_EQ(fresh.Plan(plan), 0u);
}

TEST(PendulumController, ANegativeFeedbackPlanLengthIsRejected) {
  ControllerConfig cfg;
  cfg.feedback_plan_steps = -1;
  try {
    cfg.Validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("feedback_plan_steps -1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace derivlab::pendulum

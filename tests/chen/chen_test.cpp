// Chen's oscillator: the trajectory is converged and the analytic derivatives are the true ones,
// so it can serve as the reference signal for the estimator (paper Section V-A).
#include "derivlab/chen/chen.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace derivlab {
namespace {

// An independent classic RK4 integration with a fixed step, to check the adaptive solver.
ChenState Rk4(const ChenParams& p, double duration_s, int steps) {
  ChenState x = p.x0;
  const double h = duration_s / steps;
  auto add = [](const ChenState& a, const ChenState& b, double s) {
    return ChenState{a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]};
  };
  for (int i = 0; i < steps; ++i) {
    const ChenState k1 = ChenRhs(p, x);
    const ChenState k2 = ChenRhs(p, add(x, k1, h / 2));
    const ChenState k3 = ChenRhs(p, add(x, k2, h / 2));
    const ChenState k4 = ChenRhs(p, add(x, k3, h));
    for (int k = 0; k < 3; ++k) x[k] += h / 6 * (k1[k] + 2 * k2[k] + 2 * k3[k] + k4[k]);
  }
  return x;
}

TEST(Chen, InitialSampleMatchesEquations35And36) {
  const ChenParams p;
  const auto s = SimulateChen(p, 0.001, 0.001);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].t_s, 0.0);
  EXPECT_EQ(s[0].x1, -10.0);
  EXPECT_EQ(s[0].x2, 0.0);
  EXPECT_EQ(s[0].x3, 20.0);
  EXPECT_DOUBLE_EQ(s[0].dx1, 35.0 * (0.0 + 10.0));                            // eq. (35)
  EXPECT_DOUBLE_EQ(s[0].ddx1, 35.0 * (28.0 * (-10.0) - 0.0 + 10.0 * 20.0));   // eq. (36)
  EXPECT_DOUBLE_EQ(s[0].Derivative(0), s[0].x1);
  EXPECT_DOUBLE_EQ(s[0].Derivative(2), s[0].ddx1);
  EXPECT_THROW(s[0].Derivative(4), std::out_of_range);
  EXPECT_DOUBLE_EQ(s[1].t_s, 0.001);
}

TEST(Chen, TrajectoryIsConvergedOverThreeSeconds) {
  // Tightening the integrator's tolerance (1e-12 → 1e-13) and an independent fixed-step RK4
  // with 2^20 and 2^21 steps all agree on x1(3 s) to better than 1e-9 (x2, x3: 1e-9 relative;
  // what is left is rounding amplified by the chaos, not truncation error).
  ChenParams p;
  const ChenSample ref = SimulateChen(p, 0.001, 3.0).back();
  ChenParams tight = p;
  tight.abs_tol = tight.rel_tol = 1e-13;
  const ChenSample tighter = SimulateChen(tight, 0.001, 3.0).back();
  EXPECT_NEAR(ref.x1, tighter.x1, 1e-9);
  EXPECT_NEAR(ref.x2, tighter.x2, 1e-9 * std::abs(ref.x2));
  EXPECT_NEAR(ref.x3, tighter.x3, 1e-9 * std::abs(ref.x3));

  const ChenState rk_h = Rk4(p, 3.0, 1 << 20);
  const ChenState rk_h2 = Rk4(p, 3.0, 1 << 21);
  EXPECT_NEAR(rk_h[0], rk_h2[0], 1e-9) << "RK4 itself is not converged";
  EXPECT_NEAR(ref.x1, rk_h2[0], 1e-9);
  EXPECT_NEAR(ref.x2, rk_h2[1], 1e-9 * std::abs(ref.x2));
  EXPECT_NEAR(ref.x3, rk_h2[2], 1e-9 * std::abs(ref.x3));
  // A chaotic trajectory that went somewhere: not stuck at the initial state.
  EXPECT_GT(std::abs(ref.x1 - p.x0[0]), 1.0);
}

TEST(Chen, SamplingRateDoesNotChangeTheTrajectory) {
  const ChenParams p;
  const auto coarse = SimulateChen(p, 0.001, 3.0);
  const auto fine = SimulateChen(p, 0.0005, 3.0);
  ASSERT_EQ(coarse.size(), 3001u);
  ASSERT_EQ(fine.size(), 6001u);
  double worst = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < coarse.size(); ++k) {
    ASSERT_DOUBLE_EQ(coarse[k].t_s, fine[2 * k].t_s);
    worst = std::max(worst, std::abs(coarse[k].x1 - fine[2 * k].x1));
    scale = std::max(scale, std::abs(coarse[k].x1));
  }
  EXPECT_GT(scale, 10.0);
  EXPECT_LT(worst, 1e-9 * scale);
}

TEST(Chen, AnalyticDerivativesMatchTheTrajectory) {
  // Five-point central differences of the sampled trajectory (error O(h^4)) reproduce the
  // analytic ẋ1, ẍ1 and x1''' everywhere along 3 s.
  const ChenParams p;
  const double h = 1e-4;
  const auto s = SimulateChen(p, h, 3.0);
  double worst1 = 0.0, worst2 = 0.0, worst3 = 0.0, scale1 = 0.0, scale2 = 0.0, scale3 = 0.0;
  auto d5 = [&](std::size_t k, auto get) {
    return (get(s[k - 2]) - 8 * get(s[k - 1]) + 8 * get(s[k + 1]) - get(s[k + 2])) / (12 * h);
  };
  for (std::size_t k = 2; k + 2 < s.size(); ++k) {
    worst1 = std::max(worst1, std::abs(d5(k, [](const ChenSample& q) { return q.x1; }) - s[k].dx1));
    worst2 = std::max(worst2, std::abs(d5(k, [](const ChenSample& q) { return q.dx1; }) - s[k].ddx1));
    worst3 = std::max(worst3, std::abs(d5(k, [](const ChenSample& q) { return q.ddx1; }) - s[k].dddx1));
    scale1 = std::max(scale1, std::abs(s[k].dx1));
    scale2 = std::max(scale2, std::abs(s[k].ddx1));
    scale3 = std::max(scale3, std::abs(s[k].dddx1));
  }
  EXPECT_LT(worst1, 1e-6 * scale1);
  EXPECT_LT(worst2, 1e-6 * scale2);
  EXPECT_LT(worst3, 1e-6 * scale3);
}

TEST(Chen, StepperAdvancesLikeSimulate) {
  const ChenParams p;
  ChenStepper stepper(p);
  const auto s = SimulateChen(p, 0.01, 1.0);
  for (std::size_t k = 1; k < s.size(); ++k) {
    const ChenSample q = stepper.AdvanceTo(static_cast<double>(k) * 0.01);
    EXPECT_DOUBLE_EQ(q.x1, s[k].x1);
  }
  EXPECT_DOUBLE_EQ(stepper.t_s(), 1.0);
  EXPECT_THROW(stepper.AdvanceTo(0.5), std::invalid_argument);
  EXPECT_DOUBLE_EQ(stepper.t_s(), 1.0);  // unchanged by the refused call
}

TEST(Chen, BadArgumentsAreRefusedWithTheValue) {
  ChenParams p;
  EXPECT_THROW(SimulateChen(p, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SimulateChen(p, -0.001, 1.0), std::invalid_argument);
  EXPECT_THROW(SimulateChen(p, NAN, 1.0), std::invalid_argument);
  EXPECT_THROW(SimulateChen(p, 0.001, 0.0), std::invalid_argument);
  EXPECT_THROW(SimulateChen(p, 0.001, 1.0005), std::invalid_argument);
  p.a = NAN;
  try {
    ChenStepper stepper(p);
    FAIL() << "NaN parameter accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a "), std::string::npos) << e.what();
  }
  ChenParams q;
  q.rel_tol = 0.0;
  EXPECT_THROW(ChenStepper{q}, std::invalid_argument);
}

}  // namespace
}  // namespace derivlab

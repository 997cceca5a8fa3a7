#include "derivlab/pendulum/lqr.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace derivlab::pendulum {
namespace {

TEST(Lqr, ScalarCareMatchesTheClosedForm) {
  // 2aX − X²b²/r + q = 0 → X = r(a + sqrt(a² + b²q/r))/b².
  Eigen::MatrixXd a(1, 1), b(1, 1), q(1, 1), r(1, 1);
  a << 1.0;
  b << 2.0;
  q << 3.0;
  r << 0.5;
  const CareSolution s = SolveCare(a, b, q, r);
  const double x = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * 3.0 / 0.5)) / 4.0;
  EXPECT_NEAR(s.x(0, 0), x, 1e-12);
  EXPECT_NEAR(s.k(0, 0), 2.0 * x / 0.5, 1e-11);
}

TEST(Lqr, DoubleIntegratorMatchesTheClosedForm) {
  // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: K = [1, sqrt(3)].
  Eigen::MatrixXd a(2, 2), b(2, 1), q = Eigen::MatrixXd::Identity(2, 2), r(1, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  r << 1;
  const CareSolution s = SolveCare(a, b, q, r);
  EXPECT_NEAR(s.k(0, 0), 1.0, 1e-10);
  EXPECT_NEAR(s.k(0, 1), std::sqrt(3.0), 1e-10);
  EXPECT_LT(s.residual, 1e-10);
}

TEST(Lqr, UprightPendulumClosedLoopIsStable) {
  const PendulumParams p;
  const LinearModel m = UprightModel(p);
  // The open loop is unstable (pole at +sqrt(g l/(J/m))).
  EXPECT_GT(m.a.eigenvalues().real().maxCoeff(), 3.0);
  const LqrWeights w;
  Eigen::MatrixXd q = Eigen::Vector4d(w.q_x, w.q_v, w.q_phi, w.q_omega).asDiagonal();
  Eigen::MatrixXd r(1, 1);
  r << w.r_accel;
  const CareSolution s = SolveCare(m.a, m.b, q, r);
  EXPECT_LT(s.residual, 1e-9);
  const Eigen::Matrix4d cl = m.a - m.b * s.k;
  EXPECT_LT(cl.eigenvalues().real().maxCoeff(), -0.1);
  // X is symmetric positive definite.
  EXPECT_NEAR((s.x - s.x.transpose()).norm(), 0.0, 1e-9);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s.x).eigenvalues().minCoeff(), 0.0);
  const Eigen::RowVector4d k = UprightLqrGain(p, w);
  EXPECT_NEAR((k - s.k.row(0)).norm(), 0.0, 1e-9);
  // An LQR has a gain margin of at least 1/2 … ∞: stable with half the gain or ten times it.
  for (double scale : {0.55, 10.0}) {
    const Eigen::Matrix4d c2 = m.a - scale * m.b * s.k;
    EXPECT_LT(c2.eigenvalues().real().maxCoeff(), 0.0) << scale;
  }
}

TEST(Lqr, RejectsAnUncontrollableSystemAndBadWeights) {
  Eigen::MatrixXd a(2, 2), b(2, 1), q = Eigen::MatrixXd::Identity(2, 2), r(1, 1);
  a << 1, 0, 0, 2;  // unstable mode 2 unreachable
  b << 1, 0;
  r << 1;
  EXPECT_THROW(SolveCare(a, b, q, r), std::runtime_error);
  r << -1;
  EXPECT_THROW(SolveCare(a, b, q, r), std::invalid_argument);
  LqrWeights w;
  w.q_phi = -1;
  try {
    w.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("q_phi"), std::string::npos);
  }
}

}  // namespace
}  // namespace derivlab::pendulum

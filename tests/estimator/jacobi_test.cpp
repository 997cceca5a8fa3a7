// The Jacobi (algebraic) family: least squares at α = β = 0, exact on polynomials of degree ≤ M
// for any weight, online FIR and exact fit on irregular windows, refusals, the AlgDiff delay.
#include "derivlab/estimator/jacobi.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "derivlab/estimator/theory.h"

namespace derivlab::estimator {
namespace {

constexpr double kTs = 0.001;

DifferentiatorSpec Jacobi(int deriv, int order, int n, double alpha, double beta) {
  DifferentiatorSpec s;
  s.family = Family::kJacobi;
  s.deriv = deriv;
  s.order = order;
  s.n = n;
  s.ts_s = kTs;
  s.alpha = alpha;
  s.beta = beta;
  return s;
}

// A polynomial of degree `degree` with its derivatives: Σ c_l t^l, c_l = 1/(l+1).
double Poly(double t, int degree, int k) {
  double s = 0.0;
  for (int l = k; l <= degree; ++l) {
    double f = 1.0;
    for (int i = 0; i < k; ++i) f *= l - i;
    s += f / (l + 1.0) * std::pow(t, l - k);
  }
  return s;
}

TEST(Jacobi, AlphaBetaZeroIsLeastSquares) {
  for (int order = 0; order <= kMaxOrder; ++order) {
    for (int n : {order, order + 3, 50}) {
      const auto rows = JacobiFirWeights(Jacobi(0, order, n, 0.0, 0.0));
      for (int j = 0; j <= order; ++j) {
        const Design ls({j, order, n, kTs, EvalPoint::End()});
        double scale = 0.0;
        for (double w : ls.weights()) scale = std::max(scale, std::abs(w));
        for (int i = 0; i <= n; ++i) {
          EXPECT_NEAR(rows[j][i], ls.weights()[i], 1e-12 * scale)
              << "M=" << order << " n=" << n << " j=" << j << " i=" << i;
        }
      }
    }
  }
}

TEST(Jacobi, SampleWeightsFollowTheConvention) {
  // α shapes the newest end: α = 1 weights the newest sample least, β = 1 the oldest.
  const auto a = JacobiSampleWeights(9, 1.0, 0.0);
  EXPECT_NEAR(a.front(), 1.0 - 0.05, 1e-15);
  EXPECT_NEAR(a.back(), 0.05, 1e-15);
  const auto b = JacobiSampleWeights(9, 0.0, 1.0);
  EXPECT_NEAR(b.front(), 0.05, 1e-15);
  EXPECT_NEAR(b.back(), 0.95, 1e-15);
  for (double w : JacobiSampleWeights(9, -0.9, -0.9)) EXPECT_TRUE(std::isfinite(w) && w > 0.0);
  EXPECT_THROW(JacobiSampleWeights(9, -1.0, 0.0), std::invalid_argument);
}

TEST(Jacobi, ExactOnPolynomialsUpToTheOrderForAnyWeight) {
  for (double alpha : {-0.5, 0.0, 1.0, 3.0}) {
    for (double beta : {-0.7, 0.0, 2.0}) {
      for (int order = 1; order <= 4; ++order) {
        const int n = 30;
        JacobiDifferentiator d(Jacobi(1, order, n, alpha, beta));
        const double t0 = 0.3;
        for (int i = 0; i <= n + 5; ++i) d.Push(t0 + i * kTs, Poly(t0 + i * kTs, order, 0));
        const Estimate& e = d.Current();
        ASSERT_EQ(e.status, EstimateStatus::kReady);
        const double t = t0 + (n + 5) * kTs;
        EXPECT_DOUBLE_EQ(e.t_s, t);
        const auto rows = JacobiFirWeights(d.spec());
        for (int k = 0; k <= order; ++k) {
          // Rounding: the samples' error (|y| ≤ 5, eps) amplified by the weights' L1 norm,
          // which grows as T^{−k} (1e6 for the 4th derivative of a 30 ms window).
          double l1 = 0.0;
          for (double w : rows[k]) l1 += std::abs(w);
          EXPECT_NEAR(e.d[k], Poly(t, order, k), 1e-12 * l1 * 5.0)
              << "alpha=" << alpha << " beta=" << beta << " M=" << order << " k=" << k;
        }
      }
    }
  }
}

TEST(Jacobi, IrregularTimesUseTheExactWeightedFit) {
  JacobiDifferentiator d(Jacobi(1, 2, 20, 1.0, 0.5));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jitter(-0.2 * kTs, 0.2 * kTs);
  double t = 0.0;
  for (int i = 0; i < 60; ++i) {
    const double ti = i * kTs + (i > 0 ? jitter(rng) : 0.0);
    t = ti;
    d.Push(ti, Poly(ti, 2, 0));
  }
  const Estimate& e = d.Current();
  EXPECT_EQ(e.status, EstimateStatus::kReady);  // jitter, no gap
  EXPECT_NEAR(e.d[1], Poly(t, 2, 1), 1e-7);
  EXPECT_NEAR(e.d[2], Poly(t, 2, 2), 1e-5);
}

TEST(Jacobi, ExactFitOnNearlyUniformTimesAgreesWithTheFir) {
  // Jitter of 3e-6·Ts is above the uniform tolerance (1e-6·Ts), so this window takes the exact
  // fit on the actual times; its sample weights follow the same τ rule, so it must agree with
  // the uniform FIR to the size of the jitter.
  const DifferentiatorSpec spec = Jacobi(1, 2, 30, 2.0, 0.5);
  JacobiDifferentiator uniform(spec), jittered(spec);
  for (int i = 0; i < 60; ++i) {
    const double t = i * kTs;
    const double y = std::sin(20.0 * t) + 0.2 * std::cos(90.0 * t);
    uniform.Push(t, y);
    jittered.Push(t + ((i % 2) ? 3e-6 * kTs : 0.0), y);
  }
  const Estimate& a = uniform.Current();
  const Estimate& b = jittered.Current();
  ASSERT_EQ(a.status, EstimateStatus::kReady);
  ASSERT_EQ(b.status, EstimateStatus::kReady);
  for (int k = 0; k <= 2; ++k) {
    EXPECT_NEAR(b.d[k], a.d[k], 1e-6 * std::max(1.0, std::abs(a.d[k]))) << k;
  }
}

TEST(Jacobi, NotReadyUntilTheWindowThenDegradedOnAGap) {
  JacobiDifferentiator d(Jacobi(1, 1, 10, 0.5, 0.5));
  for (int i = 0; i < 10; ++i) {
    d.Push(i * kTs, 3.0 * i * kTs);
    EXPECT_EQ(d.Current().status, EstimateStatus::kNotReady) << i;
    EXPECT_TRUE(std::isnan(d.Current().d[1]));
  }
  d.Push(10 * kTs, 30 * kTs);
  ASSERT_EQ(d.Current().status, EstimateStatus::kReady);
  EXPECT_NEAR(d.Current().d[1], 3.0, 1e-9);
  // Three samples missing: the window has a gap, the fit on the samples present is still exact
  // on the ramp.
  d.Push(14 * kTs, 42 * kTs);
  EXPECT_EQ(d.Current().status, EstimateStatus::kDegraded);
  EXPECT_NEAR(d.Current().d[1], 3.0, 1e-9);
  EXPECT_EQ(d.counters().gaps, 1u);
  EXPECT_EQ(d.counters().degraded_estimates, 1u);
  // Once the gap has left the window the estimate is ready again.
  for (int i = 15; i <= 25; ++i) d.Push(i * kTs, 3.0 * i * kTs);
  EXPECT_EQ(d.Current().status, EstimateStatus::kReady);
}

TEST(Jacobi, RefusedSamplesAreCountedAndLeaveTheStateUnchanged) {
  JacobiDifferentiator d(Jacobi(1, 2, 15, 1.0, 1.0));
  for (int i = 0; i <= 20; ++i) d.Push(i * kTs, std::sin(i * kTs * 10.0));
  const Estimate before = d.Current();
  EXPECT_EQ(d.Push(20 * kTs, 5.0), Refusal::kDuplicate);
  EXPECT_EQ(d.Push(19 * kTs, 5.0), Refusal::kOutOfOrder);
  EXPECT_EQ(d.Push(21 * kTs, std::numeric_limits<double>::quiet_NaN()), Refusal::kNonFinite);
  EXPECT_EQ(d.Push(std::numeric_limits<double>::infinity(), 1.0), Refusal::kNonFinite);
  const Estimate& after = d.Current();
  for (int k = 0; k <= 2; ++k) EXPECT_EQ(after.d[k], before.d[k]);
  EXPECT_EQ(d.counters().rejected_duplicate, 1u);
  EXPECT_EQ(d.counters().rejected_out_of_order, 1u);
  EXPECT_EQ(d.counters().rejected_non_finite, 2u);
  EXPECT_EQ(d.counters().accepted, 21u);
}

TEST(Jacobi, OnlineEstimateIsTheFir) {
  const DifferentiatorSpec spec = Jacobi(2, 3, 25, 2.0, 0.5);
  JacobiDifferentiator d(spec);
  const auto h = *d.ImpulseResponse();  // newest first
  ASSERT_EQ(h.size(), 26u);
  std::vector<double> y;
  for (int i = 0; i < 80; ++i) {
    y.push_back(std::cos(13.0 * i * kTs) + 0.1 * (i % 7));
    d.Push(i * kTs, y.back());
  }
  double fir = 0.0;
  for (std::size_t k = 0; k < h.size(); ++k) fir += h[k] * y[y.size() - 1 - k];
  EXPECT_NEAR(d.Current().d[2], fir, 1e-9 * std::abs(fir) + 1e-6);
}

TEST(Jacobi, ReconfigureKeepsTheSamplesAndRefusesBadSpecs) {
  JacobiDifferentiator d(Jacobi(1, 1, 20, 0.0, 0.0));
  for (int i = 0; i <= 30; ++i) d.Push(i * kTs, 2.0 * i * kTs);
  d.Reconfigure(Jacobi(1, 2, 10, 1.0, 1.0));  // shorter: ready at once
  EXPECT_EQ(d.Current().status, EstimateStatus::kReady);
  EXPECT_NEAR(d.Current().d[1], 2.0, 1e-9);
  EXPECT_THROW(d.Reconfigure(Jacobi(3, 2, 10, 0.0, 0.0)), std::invalid_argument);
  EXPECT_THROW(d.Reconfigure(Jacobi(1, 2, 10, -1.0, 0.0)), std::invalid_argument);
  DifferentiatorSpec other = Jacobi(1, 1, 10, 0.0, 0.0);
  other.family = Family::kLeastSquares;
  EXPECT_THROW(d.Reconfigure(other), std::invalid_argument);
  EXPECT_EQ(d.spec().n, 10);
  EXPECT_EQ(d.counters().reconfigurations, 1u);
  d.Reset();
  d.Push(1.0, 1.0);
  EXPECT_FALSE(d.Current().ready());
  EXPECT_THROW(JacobiDifferentiator{Jacobi(1, 3, 2, 0.0, 0.0)}, std::invalid_argument);
  EXPECT_THROW(MakeJacobi(Jacobi(1, 1, 10, 0.0, -1.5)), std::invalid_argument);
}

TEST(Jacobi, LongWindowDelayApproachesAlgDiffFormula) {
  // M = j: the continuous-time delay T(α+j+1)/(α+β+2j+2) (AlgDiff's δ_t for α_A = α + j,
  // β_A = β + j, N = 0); the midpoint rule differs by O(Ts).
  const int n = 4000;
  for (int j : {0, 1}) {
    for (auto [alpha, beta] : {std::pair{0.0, 0.0}, {1.0, 0.0}, {2.0, 3.0}, {-0.5, 0.5}}) {
      const auto h = *JacobiDifferentiator(Jacobi(j, j, n, alpha, beta)).ImpulseResponse();
      const double window = n * kTs;
      const double expected = window * (alpha + j + 1.0) / (alpha + beta + 2.0 * j + 2.0);
      EXPECT_NEAR(theory::Delay(h, kTs, j), expected, 2e-3 * window)
          << "j=" << j << " alpha=" << alpha << " beta=" << beta;
    }
  }
}

}  // namespace
}  // namespace derivlab::estimator

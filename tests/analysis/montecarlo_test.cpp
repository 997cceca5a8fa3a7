// Monte Carlo noise check: the empirical variance matches Σh²σ² (and the CRB) within the
// statistical error of K trials; the test polynomial is reproduced without bias.
#include "derivlab/analysis/montecarlo.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace derivlab::analysis {
namespace {

MonteCarloSpec Spec(int deriv, int order, int n, double ts, double sigma, std::int64_t trials) {
  MonteCarloSpec s;
  s.design.deriv = deriv;
  s.design.order = order;
  s.design.n = n;
  s.design.ts_s = ts;
  s.sigma = sigma;
  s.trials = trials;
  return s;
}

TEST(MonteCarlo, EmpiricalVarianceMatchesPredictionAndCrb) {
  for (auto [j, m] : {std::pair{1, 1}, std::pair{1, 2}, std::pair{2, 2}}) {
    const auto r = RunMonteCarlo(Spec(j, m, 100, 0.001, 0.01, 20000));
    EXPECT_NEAR(r.ratio, 1.0, 0.03) << "j=" << j << " M=" << m;
    // 3 % is 3 standard errors of the ratio (√(2/K) = 1 %): failing means a real deviation.
    EXPECT_NEAR(r.ratio_std, 0.01, 1e-4);
    EXPECT_NEAR(r.crb_variance, r.predicted_variance, 1e-6 * r.predicted_variance);  // eq. (17)
    EXPECT_LT(std::abs(r.mean_error), 5 * r.mean_error_std) << "biased estimate";
    EXPECT_EQ(r.trials, 20000);
  }
}

TEST(MonteCarlo, DetectsAWrongNoiseLevel) {
  // The check can fail: the ratio moves with the actual noise power.
  auto spec = Spec(1, 1, 50, 0.001, 0.02, 5000);
  const auto r = RunMonteCarlo(spec);
  const estimator::Design design(spec.design);
  EXPECT_NEAR(r.empirical_variance / (design.NoiseGainExact() * 0.01 * 0.01), 4.0, 0.4);
}

TEST(MonteCarlo, IsDeterministicForASeed) {
  auto spec = Spec(1, 2, 40, 0.01, 0.1, 500);
  const auto a = RunMonteCarlo(spec);
  const auto b = RunMonteCarlo(spec);
  EXPECT_EQ(a.empirical_variance, b.empirical_variance);
  spec.seed = 2;
  const auto c = RunMonteCarlo(spec);
  EXPECT_NE(a.empirical_variance, c.empirical_variance);
}

TEST(MonteCarlo, ReportsProgressUpToTheTotal) {
  std::int64_t last = 0, calls = 0;
  RunMonteCarlo(Spec(1, 1, 20, 0.01, 0.1, 1000), [&](std::int64_t done, std::int64_t total) {
    EXPECT_GT(done, last);
    EXPECT_EQ(total, 1000);
    last = done;
    ++calls;
  });
  EXPECT_EQ(last, 1000);
  EXPECT_GE(calls, 10);
}

TEST(MonteCarlo, TestPolynomialDerivativesAreConsistent) {
  const double T = 0.25, t = 0.1, h = 1e-5;
  for (int order = 1; order <= estimator::kMaxOrder; ++order) {
    for (int j = 1; j <= order; ++j) {
      const double numeric = (TestPolynomial(t + h, j - 1, order, T) -
                              TestPolynomial(t - h, j - 1, order, T)) / (2 * h);
      EXPECT_NEAR(TestPolynomial(t, j, order, T), numeric,
                  1e-6 * std::max(1.0, std::abs(numeric))) << "order " << order << " j " << j;
    }
    EXPECT_EQ(TestPolynomial(t, order + 1, order, T), 0.0);
  }
}

TEST(MonteCarlo, RefusesBadSpecs) {
  EXPECT_THROW(RunMonteCarlo(Spec(1, 1, 50, 0.001, 0.0, 100)), std::invalid_argument);
  EXPECT_THROW(RunMonteCarlo(Spec(1, 1, 50, 0.001, NAN, 100)), std::invalid_argument);
  EXPECT_THROW(RunMonteCarlo(Spec(1, 1, 50, 0.001, 0.1, 1)), std::invalid_argument);
  EXPECT_THROW(RunMonteCarlo(Spec(2, 1, 50, 0.001, 0.1, 100)), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::analysis

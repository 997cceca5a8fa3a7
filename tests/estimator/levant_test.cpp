// Levant's differentiator: accuracy scaling on polynomials, robustness to bounded noise,
// refused samples, reconfiguration without a jump.
#include "derivlab/estimator/levant.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace derivlab::estimator {
namespace {

DifferentiatorSpec Spec(int n, int j, double lipschitz, double ts) {
  DifferentiatorSpec s;
  s.family = Family::kLevant;
  s.deriv = j;
  s.levant_order = n;
  s.lipschitz = lipschitz;
  s.ts_s = ts;
  return s;
}

// A polynomial Σ c_m t^m of degree `degree` and its derivatives.
struct Poly {
  std::vector<double> c;
  double D(int a, double t) const {
    double v = 0.0;
    for (int m = a; m < static_cast<int>(c.size()); ++m) {
      double f = 1.0;
      for (int i = 0; i < a; ++i) f *= m - i;
      v += c[m] * f * std::pow(t, m - a);
    }
    return v;
  }
};

// The worst error of each derivative over [t_from, t_end] for sampling step tau.
std::vector<double> WorstError(int n, double lipschitz, double tau, const Poly& f, double t_from,
                               double t_end, double noise = 0.0, unsigned seed = 1) {
  LevantDifferentiator lev(Spec(n, 0, lipschitz, tau));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-noise, noise);
  std::vector<double> worst(n + 1, 0.0);
  const long long steps = std::llround(t_end / tau);
  for (long long k = 0; k <= steps; ++k) {
    const double t = k * tau;
    lev.Push(t, f.D(0, t) + (noise > 0 ? u(rng) : 0.0));
    if (t < t_from) continue;
    const Estimate& e = lev.Current();
    if (!e.ready()) return {};
    for (int a = 0; a <= n; ++a) worst[a] = std::max(worst[a], std::abs(e.d[a] - f.D(a, t)));
  }
  return worst;
}

Poly Smooth(int degree) {
  Poly f{{1.0, 0.5, -0.3, 0.05, -0.005, 0.0003}};
  f.c.resize(degree + 1);
  return f;
}

// Livne & Levant (2014): on a noiseless input with |f^(n+1)| ≤ L the error of z_j is
// μ_j·L·τ^(n+1−j): halving τ divides it by about 2^(n+1−j). Here f is a polynomial of degree n
// (f^(n+1) = 0 ≤ L), so the error is the discretisation's alone.
TEST(Levant, ErrorOnAPolynomialShrinksAsLTauToTheTheoreticalPower) {
  const double lipschitz = 10.0;
  for (int n = 1; n <= 5; ++n) {
    const Poly f = Smooth(n);
    const auto coarse = WorstError(n, lipschitz, 4e-3, f, 6.0, 8.0);
    const auto fine = WorstError(n, lipschitz, 2e-3, f, 6.0, 8.0);
    ASSERT_EQ(coarse.size(), static_cast<std::size_t>(n + 1));
    ASSERT_EQ(fine.size(), static_cast<std::size_t>(n + 1));
    for (int j = 0; j <= n; ++j) {
      const double expected = std::pow(2.0, n + 1 - j);
      const double ratio = coarse[j] / fine[j];
      EXPECT_GT(ratio, 0.6 * expected) << "n=" << n << " j=" << j;
      // The constant μ_j stays O(1)..O(1e3) (seen: 1 to 2.4e3, growing with n).
      EXPECT_LT(fine[j], 1e4 * lipschitz * std::pow(2e-3, n + 1 - j)) << "n=" << n << " j=" << j;
      std::printf("n=%d j=%d worst %.3g (tau 4ms) %.3g (tau 2ms) ratio %.3g expected %.0f\n", n,
                  j, coarse[j], fine[j], ratio, expected);
    }
  }
}

// Bounded noise |η| ≤ ε: the error stays within μ_j·L·ρ^(n+1−j), ρ = max(τ, (ε/L)^(1/(n+1))),
// over a long run (no blow-up).
TEST(Levant, BoundedNoiseGivesABoundedError) {
  const double lipschitz = 10.0, tau = 1e-3;
  for (int n = 1; n <= 5; ++n) {
    for (double eps : {1e-4, 1e-2}) {
      const auto worst = WorstError(n, lipschitz, tau, Smooth(n), 6.0, 30.0, eps, 5 + n);
      ASSERT_EQ(worst.size(), static_cast<std::size_t>(n + 1));
      const double rho = std::max(tau, std::pow(eps / lipschitz, 1.0 / (n + 1)));
      for (int j = 0; j <= n; ++j) {
        EXPECT_TRUE(std::isfinite(worst[j]));
        // Seen: μ_j ≤ 2.4.
        EXPECT_LT(worst[j], 10.0 * lipschitz * std::pow(rho, n + 1 - j))
            << "n=" << n << " eps=" << eps << " j=" << j;
      }
    }
  }
}

// Order 0 (z' = −λ_0 L sign(z − f)) holds a constant exactly and tracks a ramp of slope below
// λ_0·L with an error of at most one step λ_0·L·τ plus the ramp's advance in one step.
TEST(Levant, OrderZeroIsTheSignFilter) {
  const double tau = 1e-3, lipschitz = 10.0;
  LevantDifferentiator lev(Spec(0, 0, lipschitz, tau));
  double worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * tau;
    const double f = t < 1.0 ? 2.0 : 2.0 + 5.0 * (t - 1.0);
    lev.Push(t, f);
    if (k < 1000 && lev.Current().ready()) {
      EXPECT_EQ(lev.Current().d[0], 2.0);
    }
    if (t > 1.5) worst = std::max(worst, std::abs(lev.Current().d[0] - f));
  }
  // z(t_k) has seen f up to t_(k−1): one step of the ramp on top of the sign step.
  EXPECT_LE(worst, (1.1 * lipschitz + 5.0) * tau * (1 + 1e-9));
}

TEST(Levant, NotReadyDuringTheWarmUpThenReady) {
  const DifferentiatorSpec s = Spec(2, 1, 10.0, 1e-3);
  LevantDifferentiator lev(s);
  EXPECT_FALSE(lev.Current().ready());
  const int warm = LevantWarmupSamples(s);
  EXPECT_EQ(warm, 300);
  for (int k = 0; k < warm; ++k) {
    lev.Push(k * 1e-3, 1.0);
    const Estimate& e = lev.Current();
    EXPECT_EQ(e.ready(), k + 1 >= warm) << k;
    if (!e.ready()) {
      EXPECT_TRUE(std::isnan(e.d[1]));
    }
  }
  EXPECT_EQ(lev.Current().order, 2);
  EXPECT_FALSE(lev.ImpulseResponse().has_value());
  lev.Reset();
  EXPECT_FALSE(lev.Current().ready());
  EXPECT_EQ(lev.counters().accepted, static_cast<std::uint64_t>(warm));
}

TEST(Levant, RefusesAndCountsBadSamplesWithoutChangingTheState) {
  const DifferentiatorSpec s = Spec(3, 1, 50.0, 1e-3);
  LevantDifferentiator clean(s), dirty(s);
  const double nan = std::nan("");
  for (int k = 0; k < 1000; ++k) {
    const double t = k * 1e-3, y = std::sin(2 * t);
    clean.Push(t, y);
    ASSERT_EQ(dirty.Push(t, y), Refusal::kNone);
    if (k % 100 == 10) {
      EXPECT_EQ(dirty.Push(t, 9.0), Refusal::kDuplicate);
      EXPECT_EQ(dirty.Push(t - 0.5e-3, 9.0), Refusal::kOutOfOrder);
      EXPECT_EQ(dirty.Push(t + 0.5e-3, nan), Refusal::kNonFinite);
      EXPECT_EQ(dirty.Push(INFINITY, 1.0), Refusal::kNonFinite);
    }
  }
  EXPECT_EQ(dirty.counters().accepted, 1000u);
  EXPECT_EQ(dirty.counters().rejected_duplicate, 10u);
  EXPECT_EQ(dirty.counters().rejected_out_of_order, 10u);
  EXPECT_EQ(dirty.counters().rejected_non_finite, 20u);
  EXPECT_EQ(dirty.counters().rejected(), 40u);
  for (int a = 0; a <= 3; ++a) EXPECT_EQ(dirty.Current().d[a], clean.Current().d[a]);
}

TEST(Levant, ReconfigureChangesLWithoutAJumpAndAGapIsOneLongerStep) {
  const double tau = 1e-3;
  DifferentiatorSpec s = Spec(2, 1, 10.0, tau);
  LevantDifferentiator lev(s);
  const Poly f = Smooth(2);
  int k = 0;
  for (; k * tau < 6.0; ++k) lev.Push(k * tau, f.D(0, k * tau));
  const Estimate before = lev.Current();
  s.lipschitz = 40.0;
  lev.Reconfigure(s);
  const Estimate& after = lev.Current();
  for (int a = 0; a <= 2; ++a) EXPECT_EQ(after.d[a], before.d[a]) << a;
  EXPECT_TRUE(after.ready());
  EXPECT_EQ(lev.counters().reconfigurations, 1u);
  // With the new L the accuracy is the new L's.
  double worst = 0.0;
  for (; k * tau < 8.0; ++k) {
    lev.Push(k * tau, f.D(0, k * tau));
    if (k * tau > 7.0) worst = std::max(worst, std::abs(lev.Current().d[1] - f.D(1, k * tau)));
  }
  EXPECT_LT(worst, 10.0 * 40.0 * tau * tau);
  // A missing stretch of 20 samples: counted, and the estimate stays accurate (the Taylor
  // terms propagate the polynomial exactly).
  k += 20;
  lev.Push(k * tau, f.D(0, k * tau));
  EXPECT_EQ(lev.counters().gaps, 1u);
  EXPECT_LT(std::abs(lev.Current().d[1] - f.D(1, k * tau)), 0.05);
  // A bad spec is refused and the old one stays.
  DifferentiatorSpec bad = s;
  bad.lipschitz = 0.0;
  EXPECT_THROW(lev.Reconfigure(bad), std::invalid_argument);
  EXPECT_EQ(lev.spec().lipschitz, 40.0);
  // Another order keeps z_0..z_min.
  const double z1 = lev.Current().d[1];
  s.levant_order = 3;
  lev.Reconfigure(s);
  EXPECT_EQ(lev.Current().order, 3);
  EXPECT_FALSE(lev.Current().ready());  // the new top derivative warms up again
  for (int i = 0; i < LevantWarmupSamples(s); ++i) {
    ++k;
    lev.Push(k * tau, f.D(0, k * tau));
  }
  EXPECT_TRUE(lev.Current().ready());
  EXPECT_NEAR(lev.Current().d[1], z1, 1.0);
}

TEST(Levant, BadSpecsAreRefusedNamingTheField) {
  auto message = [](DifferentiatorSpec s) {
    try {
      MakeLevant(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const DifferentiatorSpec s = Spec(2, 1, 10.0, 1e-3);
  EXPECT_EQ(message(s), "accepted");
  DifferentiatorSpec b = s;
  b.lipschitz = -1.0;
  EXPECT_EQ(message(b), "levant: lipschitz -1 is not positive");
  b = s;
  b.levant_order = 6;
  EXPECT_NE(message(b).find("levant_order 6"), std::string::npos);
  b = s;
  b.deriv = 3;
  EXPECT_NE(message(b).find("deriv 3"), std::string::npos);
  b = s;
  b.lambdas = {1.1, 1.5};
  EXPECT_NE(message(b).find("lambdas 2 values are not levant_order+1 = 3"), std::string::npos);
  b.lambdas = {1.1, -1.5, 2.0};
  EXPECT_NE(message(b).find("lambdas[1] -1.5"), std::string::npos);
  b = s;
  b.family = Family::kKalman;
  EXPECT_NE(message(b).find("family"), std::string::npos);
}

}  // namespace
}  // namespace derivlab::estimator

// The impulse-response theory: LS's known delay and noise gain, a Monte Carlo check of the noise
// gain, and the measured delay of Jacobi and Butterworth on a degree j+1 polynomial.
#include "derivlab/estimator/theory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "derivlab/estimator/butterworth.h"
#include "derivlab/estimator/jacobi.h"
#include "derivlab/estimator/least_squares_differentiator.h"

namespace derivlab::estimator {
namespace {

constexpr double kTs = 0.001;

DifferentiatorSpec Spec(Family f, int deriv) {
  DifferentiatorSpec s;
  s.family = f;
  s.deriv = deriv;
  s.ts_s = kTs;
  return s;
}

// The delay measured on x(t) = t^{j+1}/(j+1)!: x^(j)(t) = t, so the estimate is t − τ.
double MeasuredDelay(Differentiator& d, int samples) {
  const int j = d.spec().deriv;
  double fact = 1.0;
  for (int k = 2; k <= j + 1; ++k) fact *= k;
  double t = 0.0;
  for (int i = 0; i < samples; ++i) {
    t = 0.5 + i * kTs;
    d.Push(t, std::pow(t, j + 1) / fact);
  }
  const Estimate& e = d.Current();
  EXPECT_TRUE(e.ready());
  return e.newest_t_s - e.d[j];
}

TEST(Theory, LeastSquaresDelayIsHalfTheWindowForMEqualJAndZeroForMEqualJPlusOne) {
  for (int j = 0; j <= 3; ++j) {
    for (int n : {10, 40}) {
      DifferentiatorSpec s = Spec(Family::kLeastSquares, j);
      s.n = n;
      s.order = j;
      const auto h = *LeastSquaresDifferentiator(s).ImpulseResponse();
      EXPECT_NEAR(theory::Delay(h, kTs, j), 0.5 * n * kTs, 1e-9) << "j=" << j << " n=" << n;
      EXPECT_NEAR(theory::Moment(h, kTs, j), 1.0, 1e-9);
      const Design design({j, j, n, kTs, EvalPoint::End()});
      EXPECT_NEAR(theory::NoiseGain(h), design.NoiseGainExact(),
                  1e-12 * design.NoiseGainExact());
      s.order = j + 1;
      const auto h1 = *LeastSquaresDifferentiator(s).ImpulseResponse();
      EXPECT_NEAR(theory::Delay(h1, kTs, j), 0.0, 1e-9) << "j=" << j << " n=" << n;
      const Design design1({j, j + 1, n, kTs, EvalPoint::End()});
      EXPECT_NEAR(theory::NoiseGain(h1), design1.NoiseGainExact(),
                  1e-12 * design1.NoiseGainExact());
    }
  }
}

TEST(Theory, FrequencyResponseMatchesTheDesignAndTendsToTheDelay) {
  DifferentiatorSpec s = Spec(Family::kLeastSquares, 1);
  s.order = 1;
  s.n = 30;
  const auto h = *LeastSquaresDifferentiator(s).ImpulseResponse();
  const Design design({1, 1, 30, kTs, EvalPoint::End()});
  for (double f : {0.0, 1.0, 10.0, 100.0}) {
    const std::complex<double> got = theory::FrequencyResponse(h, kTs, 2 * std::numbers::pi * f);
    const std::complex<double> want = design.Response(f).response;
    EXPECT_NEAR(got.real(), want.real(), 1e-9 * (1 + std::abs(want))) << f;
    EXPECT_NEAR(got.imag(), want.imag(), 1e-9 * (1 + std::abs(want))) << f;
  }
  const double omega = 2 * std::numbers::pi * 0.1;
  const auto ratio = theory::ResponseVsIdeal(h, kTs, omega, 1);
  EXPECT_NEAR(std::abs(ratio), 1.0, 1e-4);
  EXPECT_NEAR(-std::arg(ratio) / omega, theory::Delay(h, kTs, 1), 1e-6);
  EXPECT_NEAR(theory::ResponseVsIdeal(h, kTs, 0.0, 1).real(), 1.0, 1e-9);
}

TEST(Theory, MeasuredDelayEqualsPredictedForJacobi) {
  for (auto [alpha, beta] : {std::pair{1.0, 0.0}, {0.0, 2.0}, {-0.5, 0.5}}) {
    for (int j : {1, 2}) {
      DifferentiatorSpec s = Spec(Family::kJacobi, j);
      s.order = j;
      s.n = 40;
      s.alpha = alpha;
      s.beta = beta;
      JacobiDifferentiator d(s);
      const double predicted = theory::Delay(*d.ImpulseResponse(), kTs, j);
      EXPECT_NEAR(MeasuredDelay(d, 200), predicted, 1e-8)
          << "alpha=" << alpha << " beta=" << beta << " j=" << j;
      // M = j+1 removes the delay for any weight.
      s.order = j + 1;
      EXPECT_NEAR(theory::Delay(*JacobiDifferentiator(s).ImpulseResponse(), kTs, j), 0.0, 1e-9);
    }
  }
}

TEST(Theory, MeasuredDelayEqualsPredictedForButterworth) {
  for (int j : {0, 1, 2}) {
    for (int order : {1, 2, 4}) {
      DifferentiatorSpec s = Spec(Family::kButterworth, j);
      s.filter_order = order;
      s.cutoff_hz = 25.0;
      ButterworthDifferentiator d(s);
      const auto h = *d.ImpulseResponse();
      const double predicted = theory::Delay(h, kTs, j);
      EXPECT_GT(predicted, 0.0);
      EXPECT_NEAR(MeasuredDelay(d, 3000), predicted, 1e-6 * predicted + 1e-9)
          << "j=" << j << " N=" << order;
      EXPECT_NEAR(theory::Moment(h, kTs, j), 1.0, 1e-9) << "j=" << j << " N=" << order;
    }
  }
}

TEST(Theory, ButterworthNoiseGainMatchesMonteCarlo) {
  for (int j : {0, 1}) {
    DifferentiatorSpec s = Spec(Family::kButterworth, j);
    s.filter_order = 3;
    s.cutoff_hz = 40.0;
    ButterworthDifferentiator d(s);
    const double predicted = std::sqrt(theory::NoiseGain(*d.ImpulseResponse()));
    std::mt19937_64 rng(20261218);
    std::normal_distribution<double> noise(0.0, 1.0);
    long double sum = 0.0L, sum_sq = 0.0L;
    const int warmup = 1000, samples = 1000000;
    for (int i = 0; i < warmup + samples; ++i) {
      d.Push(i * kTs, noise(rng));
      if (i < warmup) continue;
      const double v = d.Current().d[j];
      sum += v;
      sum_sq += static_cast<long double>(v) * v;
    }
    const double mean = static_cast<double>(sum / samples);
    const double std = std::sqrt(static_cast<double>(sum_sq / samples) - mean * mean);
    EXPECT_NEAR(std / predicted, 1.0, 0.03) << "j=" << j;
  }
}

TEST(Theory, RefusesBadInput) {
  const std::vector<double> empty;
  const std::vector<double> h = {1.0, -1.0};
  EXPECT_THROW(theory::NoiseGain(empty), std::invalid_argument);
  EXPECT_THROW(theory::Moment(h, 0.0, 1), std::invalid_argument);
  EXPECT_THROW(theory::Moment(h, kTs, -1), std::invalid_argument);
  EXPECT_THROW(theory::Delay(h, kTs, 0), std::invalid_argument);  // no DC gain
  EXPECT_THROW(theory::FrequencyResponse(h, kTs, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::estimator

#include "derivlab/monitor/alignment.h"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace derivlab::monitor {
namespace {

double Poly(double t) { return 0.3 - 1.5 * t + 2.0 * t * t - 0.7 * t * t * t; }
double PolyD1(double t) { return -1.5 + 4.0 * t - 2.1 * t * t; }
double PolyD2(double t) { return 4.0 - 4.2 * t; }

TEST(LsFirWeights, ReproducesTheDerivativesOfAPolynomialOfTheFitOrder) {
  const int n = 40;
  const double ts = 0.01, t0 = 0.2;
  std::vector<double> y(n + 1);
  for (int i = 0; i <= n; ++i) y[i] = Poly(t0 + i * ts);
  auto apply = [&](const std::vector<double>& h) {
    double s = 0;
    for (int i = 0; i <= n; ++i) s += h[i] * y[i];
    return s;
  };
  const double end = n * ts;
  EXPECT_NEAR(apply(LsFirWeights(n, ts, 3, 0, end)), Poly(t0 + end), 1e-9);
  EXPECT_NEAR(apply(LsFirWeights(n, ts, 3, 1, end)), PolyD1(t0 + end), 1e-8);
  EXPECT_NEAR(apply(LsFirWeights(n, ts, 3, 2, end / 2)), PolyD2(t0 + end / 2), 1e-6);
  EXPECT_NEAR(apply(LsFirWeights(n, ts, 4, 1, 0.13)), PolyD1(t0 + 0.13), 1e-7);
}

TEST(LsFirWeights, NoiseGainOfTheSlopeMatchesTheClosedForm) {
  // For M = j = 1, Σh² = 12 / (Ts² n (n+1)(n+2)); the paper's n = 250, Ts = 1 ms gives 0.76.
  for (int n : {10, 50, 250}) {
    const double ts = 1e-3;
    const auto h = LsFirWeights(n, ts, 1, 1, n * ts);
    double g = 0;
    for (double w : h) g += w * w;
    EXPECT_NEAR(g, 12.0 / (ts * ts * n * (n + 1.0) * (n + 2.0)), 1e-9 * g) << "n " << n;
  }
  const auto h = LsFirWeights(250, 1e-3, 1, 1, 0.25);
  double g = 0;
  for (double w : h) g += w * w;
  EXPECT_NEAR(g, 0.76, 0.005);
}

TEST(LsFirWeights, RejectsBadDesigns) {
  EXPECT_THROW(LsFirWeights(10, 1e-3, 1, 2, 0.0), std::invalid_argument);
  EXPECT_THROW(LsFirWeights(1, 1e-3, 3, 1, 0.0), std::invalid_argument);
  EXPECT_THROW(LsFirWeights(10, 0.0, 1, 1, 0.0), std::invalid_argument);
  EXPECT_THROW(LsFirWeights(10, 1e-3, 1, 1, 0.02), std::invalid_argument);
}

// A smooth multi-tone signal sampled at 1 kHz (no period shorter than the search range).
double Signal(double t) {
  return std::sin(2 * std::numbers::pi * 1.3 * t) + 0.5 * std::sin(2 * std::numbers::pi * 3.1 * t + 1) +
         0.2 * std::sin(2 * std::numbers::pi * 0.37 * t + 2);
}

TEST(MeasureShift, FindsAKnownIntegerDelay) {
  const int N = 3000, shift = 25;
  std::vector<double> truth(N), est(N);
  for (int k = 0; k < N; ++k) truth[k] = Signal(k * 1e-3);
  for (int k = 0; k < N; ++k) est[k] = Signal((k - shift) * 1e-3);
  const ShiftFit fit = MeasureShift(est, 1000, truth, 1000, -100, 500);
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(fit.shift_samples, 25.0, 0.02);
  EXPECT_NEAR(fit.cost_min, 0.0, 1e-20);
}

TEST(MeasureShift, RefinesASubSampleDelayUnderNoise) {
  const int N = 4000;
  const double shift = 12.3;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<double> truth(N), est(N);
  for (int k = 0; k < N; ++k) truth[k] = Signal(k * 1e-3);
  for (int k = 0; k < N; ++k) est[k] = Signal((k - shift) * 1e-3) + noise(rng);
  // The estimate's sequence numbers start later than the truth's: alignment is by number.
  std::vector<double> est_late(est.begin() + 500, est.end());
  const ShiftFit fit = MeasureShift(est_late, 500, truth, 0, -100, 100);
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(fit.shift_samples, shift, 0.15);
}

TEST(MeasureShift, CoarseToFineFindsTheSameShiftAsTheFullSearch) {
  const int N = 3000;
  std::mt19937_64 rng(8);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<double> truth(N), est(N);
  for (int k = 0; k < N; ++k) truth[k] = Signal(k * 1e-3);
  for (int k = 0; k < N; ++k) est[k] = Signal((k - 37.6) * 1e-3) + noise(rng);
  const ShiftFit full = MeasureShift(est, 0, truth, 0, -100, 500, 100, 1);
  const ShiftFit coarse = MeasureShift(est, 0, truth, 0, -100, 500, 100, 4);
  ASSERT_TRUE(full.ok);
  ASSERT_TRUE(coarse.ok);
  EXPECT_DOUBLE_EQ(coarse.shift_samples, full.shift_samples);
  EXPECT_NEAR(coarse.shift_samples, 37.6, 0.3);  // white noise of 0.1 on 2400 pairs
}

TEST(MeasureShift, ReportsADelayOutsideTheRangeAsNotMeasured) {
  const int N = 3000;
  std::vector<double> truth(N), est(N);
  for (int k = 0; k < N; ++k) truth[k] = Signal(k * 1e-3);
  for (int k = 0; k < N; ++k) est[k] = Signal((k - 80) * 1e-3);
  const ShiftFit fit = MeasureShift(est, 0, truth, 0, -20, 40);
  EXPECT_FALSE(fit.ok);
  EXPECT_TRUE(fit.at_boundary);
  // Too few pairs: nothing measured.
  const ShiftFit tiny = MeasureShift(std::span(est).first(50), 0, truth, 0, -20, 40);
  EXPECT_FALSE(tiny.ok);
}

TEST(RunningStats, MeanStdAndRms) {
  RunningStats s;
  EXPECT_TRUE(std::isnan(s.stddev()));
  for (double x : {2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0}) s.Add(x);
  EXPECT_DOUBLE_EQ(s.mean(), 5.0);
  EXPECT_DOUBLE_EQ(s.stddev(), 2.0);
  EXPECT_NEAR(s.rms(), std::sqrt(29.0), 1e-12);
}

}  // namespace
}  // namespace derivlab::monitor

// Delay measurement by alignment: finds known shifts, to a fraction of a sample.
#include "derivlab/analysis/delay.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace derivlab::analysis {
namespace {

// A smooth, non-periodic test signal.
double Signal(double t) { return std::sin(2 * std::numbers::pi * 1.3 * t) + 0.5 * std::cos(5.1 * t * t); }

struct Pair {
  std::vector<double> truth, estimate;
};
Pair Shifted(double delay_s, double ts_s, int count, int nan_prefix = 0) {
  Pair p;
  for (int k = 0; k < count; ++k) {
    const double t = k * ts_s;
    p.truth.push_back(Signal(t));
    p.estimate.push_back(k < nan_prefix ? NAN : Signal(t - delay_s));
  }
  return p;
}

TEST(MeasureDelay, FindsAWholeSampleShift) {
  const auto p = Shifted(0.025, 0.001, 3001);
  const auto m = MeasureDelay(p.truth, p.estimate, 0.001, 60);
  EXPECT_EQ(m.best_shift, 25);
  EXPECT_NEAR(m.delay_s, 0.025, 1e-5);
  EXPECT_FALSE(m.at_edge);
  EXPECT_LT(m.rms_error_aligned, 1e-12);
  EXPECT_GT(m.rms_error, 0.01);
}

TEST(MeasureDelay, RefinesToAFractionOfASample) {
  for (double delay : {0.0123, 0.0004, -0.0037}) {
    const auto p = Shifted(delay, 0.001, 3001, 50);
    const auto m = MeasureDelay(p.truth, p.estimate, 0.001, 60);
    EXPECT_NEAR(m.delay_s, delay, 0.05e-3) << "delay " << delay;  // 1/20 of a sample
    EXPECT_EQ(m.best_shift, static_cast<int>(std::lround(delay / 0.001)));
  }
}

TEST(MeasureDelay, SkipsNotReadyEstimatesAndComparesTheSameSamples) {
  const auto p = Shifted(0.010, 0.001, 1000, 300);
  const auto m = MeasureDelay(p.truth, p.estimate, 0.001, 40);
  EXPECT_NEAR(m.delay_s, 0.010, 1e-5);
  EXPECT_EQ(m.samples, 1000 - 300 - 40);  // k ≥ 300 (ready) and k + 40 < 1000
}

TEST(MeasureDelay, ReportsAShiftBeyondTheRangeAsAtEdge) {
  const auto p = Shifted(0.050, 0.001, 2000);
  const auto m = MeasureDelay(p.truth, p.estimate, 0.001, 20);
  EXPECT_TRUE(m.at_edge);
  EXPECT_EQ(m.best_shift, 20);
}

TEST(MeasureDelay, RefusesBadArguments) {
  const auto p = Shifted(0.0, 0.001, 100);
  std::vector<double> shorter(p.truth.begin(), p.truth.end() - 1);
  EXPECT_THROW(MeasureDelay(p.truth, shorter, 0.001, 5), std::invalid_argument);
  EXPECT_THROW(MeasureDelay(p.truth, p.estimate, 0.0, 5), std::invalid_argument);
  EXPECT_THROW(MeasureDelay(p.truth, p.estimate, 0.001, 0), std::invalid_argument);
  EXPECT_THROW(MeasureDelay(p.truth, p.estimate, 0.001, 60), std::invalid_argument);
  std::vector<double> all_nan(100, NAN);
  EXPECT_THROW(MeasureDelay(p.truth, all_nan, 0.001, 5), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::analysis

#include "derivlab/monitor/latency_stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace derivlab::monitor {
namespace {

TEST(LatencyStats, NearestRankPercentilesAreExactOnKnownData) {
  std::vector<double> v(100);
  std::iota(v.begin(), v.end(), 1.0);  // 1..100 in shuffled order
  std::shuffle(v.begin(), v.end(), std::mt19937(7));
  LatencyStats s;
  for (double x : v) s.Add(x * 1e-6);
  EXPECT_TRUE(s.exact());
  EXPECT_EQ(s.count(), 100u);
  // Kept to the nanosecond: the exact ranks of 1..100 µs.
  EXPECT_DOUBLE_EQ(s.Percentile(50), 50000e-9);
  EXPECT_DOUBLE_EQ(s.Percentile(99), 99000e-9);
  EXPECT_DOUBLE_EQ(s.Percentile(100), 100000e-9);
  EXPECT_DOUBLE_EQ(s.Percentile(0), 1000e-9);
  EXPECT_DOUBLE_EQ(s.Percentile(1), 1000e-9);
  EXPECT_DOUBLE_EQ(s.Percentile(1.5), 2000e-9);
  EXPECT_DOUBLE_EQ(s.max_s(), 100e-6);
  EXPECT_DOUBLE_EQ(s.min_s(), 1e-6);
  EXPECT_NEAR(s.mean_s(), 50.5e-6, 1e-15);
}

TEST(LatencyStats, OddCountAndSingleValue) {
  LatencyStats s;
  for (double x : {5e-3, 1e-3, 3e-3}) s.Add(x);
  EXPECT_DOUBLE_EQ(s.Percentile(50), 3e-3);  // ceil(1.5) = 2nd of 1, 3, 5 ms
  EXPECT_DOUBLE_EQ(s.Percentile(99), 5e-3);
  LatencyStats one;
  one.Add(0.25);
  EXPECT_DOUBLE_EQ(one.Percentile(50), 0.25);
  EXPECT_DOUBLE_EQ(one.Percentile(99), 0.25);
}

TEST(LatencyStats, ValuesOutsideTheStoredRangeAreClampedAndCounted) {
  LatencyStats s;
  s.Add(-2e-6);  // clocks of two processes a hair apart
  s.Add(1e-3);
  s.Add(7.5);    // beyond 4.29 s (a stopped process)
  EXPECT_EQ(s.clamped(), 2u);
  EXPECT_DOUBLE_EQ(s.Percentile(0), 0.0);
  EXPECT_NEAR(s.Percentile(100), 4.294967295, 1e-9);
  EXPECT_DOUBLE_EQ(s.max_s(), 7.5);   // exact
  EXPECT_DOUBLE_EQ(s.min_s(), -2e-6);
}

TEST(LatencyStats, EmptyGivesNaNAndBadInputIsCountedNotKept) {
  LatencyStats s;
  EXPECT_TRUE(std::isnan(s.Percentile(50)));
  EXPECT_TRUE(std::isnan(s.max_s()));
  s.Add(std::nan(""));
  s.Add(INFINITY);
  s.Add(2.0);
  EXPECT_EQ(s.count(), 1u);
  EXPECT_EQ(s.rejected(), 2u);
  EXPECT_DOUBLE_EQ(s.Percentile(99), 2.0);
  EXPECT_THROW(s.Percentile(101), std::invalid_argument);
  EXPECT_THROW(s.Percentile(-1), std::invalid_argument);
  EXPECT_THROW(LatencyStats(0), std::invalid_argument);
}

TEST(LatencyStats, ReservoirBeyondTheCapStaysUnbiasedAndMaxStaysExact) {
  LatencyStats s(2000, 3);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 200000; ++i) s.Add(u(rng));
  s.Add(3.0);  // one outlier: the max must still be exact
  EXPECT_FALSE(s.exact());
  EXPECT_EQ(s.count(), 200001u);
  EXPECT_DOUBLE_EQ(s.max_s(), 3.0);
  // A uniform sample of 2000 values: p50 of U(0,1) within ~4 standard errors (0.011 each).
  EXPECT_NEAR(s.Percentile(50), 0.5, 0.045);
  EXPECT_NEAR(s.Percentile(90), 0.9, 0.03);
}

}  // namespace
}  // namespace derivlab::monitor

// derivlab/plant/sensor.h: the generic sensor model y = Q(x + eta).
#include "derivlab/plant/sensor.h"

#include <gtest/gtest.h>

#include <cmath>

namespace derivlab::plant {
namespace {

TEST(Sensor, NoiseHasTheConfiguredStdAndTheSeedRepeatsIt) {
  SensorModel a(0.5, 0.0, 42), b(0.5, 0.0, 42), c(0.5, 0.0, 43);
  double sum = 0, sum2 = 0;
  const int n = 20000;
  bool differs = false;
  for (int i = 0; i < n; ++i) {
    const double y = a.Measure(3.0);
    EXPECT_EQ(y, b.Measure(3.0));
    differs |= y != c.Measure(3.0);
    sum += y - 3.0;
    sum2 += (y - 3.0) * (y - 3.0);
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 0.02);
  EXPECT_TRUE(differs);
}

TEST(Sensor, QuantisationRoundsToTheQuantum) {
  SensorModel q(0.0, 0.25, 1);
  EXPECT_DOUBLE_EQ(q.Measure(1.1), 1.0);
  EXPECT_DOUBLE_EQ(q.Measure(1.2), 1.25);
  EXPECT_DOUBLE_EQ(q.Measure(-0.3), -0.25);
  SensorModel none(0.0, 0.0, 1);
  EXPECT_DOUBLE_EQ(none.Measure(1.2345), 1.2345);
}

TEST(Sensor, NoisyReadingsAreQuantisedToo) {
  SensorModel s(0.3, 0.1, 7);
  for (int i = 0; i < 1000; ++i) {
    const double y = s.Measure(2.0);
    EXPECT_NEAR(y / 0.1, std::nearbyint(y / 0.1), 1e-9) << y;
  }
}

}  // namespace
}  // namespace derivlab::plant

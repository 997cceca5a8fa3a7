// The plant's models, sensor and pacing without DDS.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>

#include "chen_plant.h"
#include "derivlab/config/textproto.h"
#include "pacer.h"
#include "plant.pb.h"
#include "plant_model.h"
#include "sensor.h"

namespace derivlab::plant {
namespace {

config::PlantConfig Parse(const std::string& text) {
  config::PlantConfig c;
  config::ParseTextProto(text, "plant.textproto", c);
  return c;
}

TEST(ChenPlant, FollowsTheOscillatorWithAnalyticTruth) {
  auto model = MakePlantModel(Parse("chen {}"), "plant.textproto");
  ASSERT_EQ(model->kind(), "chen");
  ASSERT_EQ(model->channels().size(), 3u);
  EXPECT_EQ(model->channels()[0], "x1");
  std::vector<TruthValue> t(3);
  model->Truth(t);
  // t = 0: the paper's x0 = (-10, 0, 20) and eq. (35): x1' = a (x2 - x1) = 350.
  EXPECT_DOUBLE_EQ(t[0].d[0], -10.0);
  EXPECT_DOUBLE_EQ(t[1].d[0], 0.0);
  EXPECT_DOUBLE_EQ(t[2].d[0], 20.0);
  EXPECT_DOUBLE_EQ(t[0].d[1], 350.0);
  EXPECT_EQ(t[0].count, 4);
  // The truth x1' agrees with a central difference of x1 over the trajectory.
  const double ts = 1e-4;
  std::vector<double> x1, dx1;
  for (int k = 0; k <= 2000; ++k) {
    model->AdvanceTo(k * ts);
    model->Truth(t);
    x1.push_back(t[0].d[0]);
    dx1.push_back(t[0].d[1]);
  }
  for (int k = 1; k < 2000; k += 97) {
    EXPECT_NEAR((x1[k + 1] - x1[k - 1]) / (2 * ts), dx1[k], 1e-3 * (1 + std::abs(dx1[k]))) << k;
  }
}

TEST(ChenPlant, ConfigValuesReachTheModelAndBadOnesAreNamed) {
  auto model = MakePlantModel(Parse("chen { a: 10 x0: [1, 2, 3] }"), "p.textproto");
  std::vector<TruthValue> t(3);
  model->Truth(t);
  EXPECT_DOUBLE_EQ(t[0].d[0], 1.0);
  EXPECT_DOUBLE_EQ(t[0].d[1], 10.0 * (2.0 - 1.0));
  try {
    MakePlantModel(Parse("chen { x0: [1] }"), "p.textproto");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_STREQ(e.what(), "p.textproto: field \"chen.x0\": value 1 values given; need 3 (x1, x2, x3) or none");
  }
  EXPECT_THROW(MakePlantModel(Parse("ts_s: 0.001"), "p.textproto"), config::ConfigError);
}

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

TEST(Pacer, RealTimeStepsAreNotEarlyAndAStallReanchors) {
  std::atomic<bool> stop{false};
  RealtimePacer p(0.002, 0.05, stop);
  timespec t0{}, t1{};
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (std::uint64_t k = 0; k <= 20; ++k) ASSERT_TRUE(p.WaitForStep(k));
  clock_gettime(CLOCK_MONOTONIC, &t1);
  const double elapsed = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  EXPECT_GE(elapsed, 20 * 0.002 - 1e-4) << "steps ran ahead of real time";
  // (A loaded machine may itself stall a step: count from here.)
  const auto overruns = p.overruns();
  timespec nap{0, 200 * 1000 * 1000};  // a 200 ms stall (> 50 ms resync threshold)
  nanosleep(&nap, nullptr);
  ASSERT_TRUE(p.WaitForStep(21));
  EXPECT_EQ(p.overruns(), overruns + 1);
  // After the re-anchor the schedule is relative to now: the next step waits again.
  clock_gettime(CLOCK_MONOTONIC, &t0);
  ASSERT_TRUE(p.WaitForStep(22));
  clock_gettime(CLOCK_MONOTONIC, &t1);
  EXPECT_GE((t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec), 0.001);
  stop = true;
  EXPECT_FALSE(p.WaitForStep(23));
}

TEST(Pacer, FreeRunStopsWhenAsked) {
  std::atomic<bool> stop{false};
  FreeRunPacer p(stop);
  EXPECT_TRUE(p.WaitForStep(0));
  stop = true;
  EXPECT_FALSE(p.WaitForStep(1));
}

}  // namespace
}  // namespace derivlab::plant

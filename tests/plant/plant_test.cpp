// The plant's models, sensor and pacing without DDS.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>

#include <numbers>

#include "derivlab/plant/chen_plant.h"
#include "derivlab/config/textproto.h"
#include "derivlab/plant/pacer.h"
#include "plant.pb.h"
#include "derivlab/plant/plant_model.h"
#include "derivlab/plant/sensor.h"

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

// The pendulum's own encoders, eq. (39)-(40): x_m = Q(x + n_x) + f_x, phi_m = Q(phi + n_phi) + f_phi.
struct Reading {
  double x, phi, x_m, phi_m;
};
std::vector<Reading> MeasureAlongARamp(const std::string& text, int n) {
  auto model = MakePlantModel(Parse(text), "plant-pendulum.textproto");
  EXPECT_TRUE(model->takes_input());
  std::vector<Reading> r;
  std::array<TruthValue, 2> t{};
  std::array<double, 2> m{};
  model->SetInput(-0.05, 2.0);  // the cart moves and the pole swings: many encoder positions
  for (int k = 0; k < n; ++k) {
    model->AdvanceTo(k * 1e-3);
    model->Truth(t);
    EXPECT_TRUE(model->Measure(m));
    r.push_back({t[0].d[0], t[1].d[0], m[0], m[1]});
  }
  return r;
}

TEST(PendulumSensors, NoiselessEncodersQuantiseAndTheAngleOffsetAddsAfter) {
  const double q = 2 * std::numbers::pi / 4096;
  const auto r = MeasureAlongARamp(
      "ts_s: 0.001 pendulum { phi_offset_rad: 0.03 sensors { angle_noise_std_rad: 0 cart_noise_std_m: 0 } }", 500);
  int distinct = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double counts = (r[k].phi_m - 0.03) / q;  // φ_m − f_φ is a whole number of counts
    EXPECT_NEAR(counts, std::nearbyint(counts), 1e-6) << k;
    EXPECT_LE(std::abs(r[k].phi_m - 0.03 - r[k].phi), q / 2 + 1e-12) << k;
    const double steps = r[k].x_m / 1e-4;  // no cart offset: x_m on the 0.1 mm grid
    EXPECT_NEAR(steps, std::nearbyint(steps), 1e-6) << k;
    EXPECT_LE(std::abs(r[k].x_m - r[k].x), 0.5e-4 + 1e-12) << k;
    distinct += k > 0 && r[k].phi_m != r[k - 1].phi_m;
  }
  EXPECT_GT(distinct, 20);  // the pole moved across many counts
  // A coarser encoder from the config.
  const auto c = MeasureAlongARamp(
      "ts_s: 0.001 pendulum { sensors { angle_counts_per_rev: 360 cart_resolution_m: 0.01 "
      "angle_noise_std_rad: 0 cart_noise_std_m: 0 } }", 200);
  for (const auto& v : c) {
    EXPECT_NEAR(v.phi_m / (2 * std::numbers::pi / 360), std::nearbyint(v.phi_m / (2 * std::numbers::pi / 360)), 1e-6);
    EXPECT_NEAR(v.x_m / 0.01, std::nearbyint(v.x_m / 0.01), 1e-6);
  }
}

TEST(PendulumSensors, CartOffsetShowsAsTheMeanErrorAndNoiseHasTheConfiguredSigma) {
  const int n = 4000;
  const auto r = MeasureAlongARamp(
      "ts_s: 0.001 noise { seed: 5 } pendulum { x_offset_m: 0.05 sensors { cart_noise_std_m: 1e-3 "
      "angle_noise_std_rad: 2e-3 } }", n);
  double sx = 0, sx2 = 0, sp = 0, sp2 = 0;
  for (const auto& v : r) {
    sx += v.x_m - v.x;
    sx2 += (v.x_m - v.x) * (v.x_m - v.x);
    sp += v.phi_m - v.phi;
    sp2 += (v.phi_m - v.phi) * (v.phi_m - v.phi);
  }
  const double mx = sx / n, sdx = std::sqrt(sx2 / n - mx * mx);
  const double mp = sp / n, sdp = std::sqrt(sp2 / n - mp * mp);
  // mean x_m − x = f_x (noise 1e-3 m: 5 standard errors of the mean = 8e-5 m)
  EXPECT_NEAR(mx, 0.05, 8e-5);
  EXPECT_NEAR(mp, 0.0, 5 * 2e-3 / std::sqrt(n));
  // σ² + q²/12 (SensorSpec's noise variance) within 5 %
  EXPECT_NEAR(sdx, std::sqrt(1e-6 + 1e-8 / 12), 0.05 * 1e-3);
  const double q = 2 * std::numbers::pi / 4096;
  EXPECT_NEAR(sdp, std::sqrt(4e-6 + q * q / 12), 0.05 * 2e-3);
  // The seed is the top-level noise.seed: the same one repeats the readings, another does not.
  const auto same = MeasureAlongARamp(
      "ts_s: 0.001 noise { seed: 5 } pendulum { x_offset_m: 0.05 sensors { cart_noise_std_m: 1e-3 "
      "angle_noise_std_rad: 2e-3 } }", 100);
  const auto other = MeasureAlongARamp(
      "ts_s: 0.001 noise { seed: 6 } pendulum { x_offset_m: 0.05 sensors { cart_noise_std_m: 1e-3 "
      "angle_noise_std_rad: 2e-3 } }", 100);
  int differs = 0;
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(same[k].x_m, r[k].x_m);
    EXPECT_EQ(same[k].phi_m, r[k].phi_m);
    differs += other[k].x_m != r[k].x_m;
  }
  EXPECT_GT(differs, 50);
}

TEST(PendulumPlant, RailHitIsAFailureThatStopsTheModel) {
  auto model = MakePlantModel(Parse("ts_s: 0.001 pendulum { rail_half_length_m: 0.7 }"), "p.textproto");
  EXPECT_EQ(model->failure(), "");
  model->SetInput(0.5, 0.0);  // from x = 0.6 m at 0.5 m/s: the end at 0.7 m after 0.2 s
  model->AdvanceTo(1.0);
  const std::string why = model->failure();
  EXPECT_EQ(why.rfind("cart hit the rail at t = 0.20", 0), 0u) << why;
  EXPECT_NE(why.find("x = 0.70"), std::string::npos) << why;
  std::array<TruthValue, 2> t{};
  model->Truth(t);
  const double x_hit = t[0].d[0];
  model->AdvanceTo(2.0);
  model->Truth(t);
  EXPECT_EQ(t[0].d[0], x_hit);  // it stays where it hit
}

TEST(ChenPlant, HasNoInputAndNoOwnSensors) {
  auto model = MakePlantModel(Parse("chen {}"), "p.textproto");
  EXPECT_FALSE(model->takes_input());
  std::array<double, 3> m{};
  EXPECT_FALSE(model->Measure(m));  // the node's generic sensor model applies
  EXPECT_EQ(model->failure(), "");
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

// derivlab/plant/pendulum_plant.h: the inverted pendulum as a plant of derivlab-plant: the
// velocity command with the actuator fault, its own encoders (eq. 39-40), the rail.
#include "derivlab/plant/pendulum_plant.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "plant_config.h"

namespace derivlab::plant {
namespace {
using testing::ParsePlantConfig;

std::unique_ptr<PlantModel> Make(const std::string& text) {
  return MakePlantModel(ParsePlantConfig(text, "plant-pendulum.textproto"), "plant-pendulum.textproto");
}

TEST(PendulumPlantModel, FollowsTheVelocityCommandWithTheActuatorFault) {
  auto m = Make("ts_s: 0.001\npendulum { actuator_gain: 0.8 }\n");
  EXPECT_EQ(m->kind(), "pendulum");
  ASSERT_EQ(m->channels().size(), 2u);
  EXPECT_EQ(m->channels()[0], "x");
  EXPECT_EQ(m->channels()[1], "phi");
  std::array<TruthValue, 2> t{};
  m->Truth(t);
  EXPECT_NEAR(t[0].d[0], 0.6, 1e-12);
  EXPECT_NEAR(t[1].d[0], std::numbers::pi, 1e-12);
  m->SetInput(-0.2, 0.0);
  m->AdvanceTo(0.5);
  m->Truth(t);
  EXPECT_NEAR(t[0].d[0], 0.6 - 0.8 * 0.2 * 0.5, 1e-9);
  EXPECT_NEAR(t[0].d[1], -0.16, 1e-12);
  EXPECT_EQ(t[1].count, 3);
}

TEST(PendulumPlantModel, AccelerationSwingsThePole) {
  auto m = Make("ts_s: 0.001\npendulum { }\n");
  m->SetInput(0.0, 1.0);
  m->AdvanceTo(0.1);
  std::array<TruthValue, 2> t{};
  m->Truth(t);
  EXPECT_GT(t[1].d[0], std::numbers::pi);  // a hanging pole lags behind a cart accelerating to +x
  EXPECT_GT(t[1].d[2], 0.0);
}

TEST(PendulumPlantModel, BadValuesNameFileAndField) {
  try {
    Make("pendulum { l_m: -1 }\n");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("plant-pendulum.textproto"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("l_m"), std::string::npos) << e.what();
  }
  // The encoders are the pendulum's own (the sensor offsets of eq. (39)-(40) are accepted now).
  try {
    Make("pendulum { sensors { angle_counts_per_rev: 0 } }\n");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("pendulum.sensors.angle_counts_per_rev"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(Make("pendulum { x_offset_m: 0.03 }\n"));
}

// The pendulum's own encoders, eq. (39)-(40): x_m = Q(x + n_x) + f_x, phi_m = Q(phi + n_phi) + f_phi.
struct Reading {
  double x, phi, x_m, phi_m;
};
std::vector<Reading> MeasureAlongARamp(const std::string& text, int n) {
  auto model = Make(text);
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
  auto model = Make("ts_s: 0.001 pendulum { rail_half_length_m: 0.7 }");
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

TEST(PendulumPlantModel, ABadConfigIsRefusedByTheConstructor) {
  pendulum::PlantConfig c;
  c.ts_s = 0.0;
  EXPECT_THROW(PendulumPlantModel m(c), std::invalid_argument);
  c = pendulum::PlantConfig{};
  PendulumPlantModel ok(c);
  EXPECT_FALSE(ok.rail_hit());
  EXPECT_TRUE(ok.takes_input());
}

}  // namespace
}  // namespace derivlab::plant

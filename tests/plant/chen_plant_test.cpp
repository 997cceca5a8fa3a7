// derivlab/plant/chen_plant.h: Chen's oscillator as a plant, with analytic truth.
#include "derivlab/plant/chen_plant.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "plant_config.h"

namespace derivlab::plant {
namespace {
using testing::ParsePlantConfig;

TEST(ChenPlant, FollowsTheOscillatorWithAnalyticTruth) {
  auto model = MakePlantModel(ParsePlantConfig("chen {}"), "plant.textproto");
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
  auto model = MakePlantModel(ParsePlantConfig("chen { a: 10 x0: [1, 2, 3] }"), "p.textproto");
  std::vector<TruthValue> t(3);
  model->Truth(t);
  EXPECT_DOUBLE_EQ(t[0].d[0], 1.0);
  EXPECT_DOUBLE_EQ(t[0].d[1], 10.0 * (2.0 - 1.0));
  try {
    MakePlantModel(ParsePlantConfig("chen { x0: [1] }"), "p.textproto");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_STREQ(e.what(), "p.textproto: field \"chen.x0\": value 1 values given; need 3 (x1, x2, x3) or none");
  }
  EXPECT_THROW(MakePlantModel(ParsePlantConfig("ts_s: 0.001"), "p.textproto"), config::ConfigError);
}

TEST(ChenPlant, HasNoInputAndNoOwnSensors) {
  auto model = MakePlantModel(ParsePlantConfig("chen {}"), "p.textproto");
  EXPECT_FALSE(model->takes_input());
  std::array<double, 3> m{};
  EXPECT_FALSE(model->Measure(m));  // the node's generic sensor model applies
  EXPECT_EQ(model->failure(), "");
}

TEST(ChenPlant, TruthOfX2AndX3IsEquation35AndInputIsIgnored) {
  ChenParams p;
  p.x0 = {1.0, 2.0, 3.0};
  ChenPlant plant(p);
  plant.SetInput(100.0, 100.0);  // no input: nothing changes
  plant.AdvanceTo(0.01);
  std::array<TruthValue, 3> t{};
  plant.Truth(t);
  const double x1 = t[0].d[0], x2 = t[1].d[0], x3 = t[2].d[0];
  EXPECT_EQ(t[1].count, 2);
  EXPECT_EQ(t[2].count, 2);
  EXPECT_NEAR(t[1].d[1], (p.c - p.a) * x1 + p.c * x2 - x1 * x3, 1e-9);  // eq. (35)
  EXPECT_NEAR(t[2].d[1], x1 * x2 - p.b * x3, 1e-9);
  ChenPlant same(p);
  same.AdvanceTo(0.01);
  std::array<TruthValue, 3> u{};
  same.Truth(u);
  EXPECT_EQ(u[0].d[0], x1);
  // Going back in time does not move the plant.
  plant.AdvanceTo(0.005);
  plant.Truth(u);
  EXPECT_EQ(u[0].d[0], x1);
}

TEST(ChenPlant, BadParametersAreRefusedNamingThem) {
  ChenParams p;
  p.a = std::nan("");
  try {
    ChenPlant plant(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a "), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace derivlab::plant

// The pendulum model behind derivlab-plant's extension point (services/plant/pendulum_plant.*).
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "derivlab/config/textproto.h"
#include "plant.pb.h"
#include "derivlab/plant/plant_model.h"

namespace derivlab::plant {
namespace {

std::unique_ptr<PlantModel> Make(const std::string& text) {
  config::PlantConfig cfg;
  config::ParseTextProto(text, "plant-pendulum.textproto", cfg);
  return MakePlantModel(cfg, "plant-pendulum.textproto");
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

}  // namespace
}  // namespace derivlab::plant

// derivlab/plant/plant_model.h: the model factory picks the config's model and refuses a
// config without one, naming the file and the field.
#include "derivlab/plant/plant_model.h"

#include <gtest/gtest.h>

#include <string>

#include "plant_config.h"

namespace derivlab::plant {
namespace {
using testing::ParsePlantConfig;

TEST(MakePlantModel, BuildsTheModelTheConfigSelects) {
  EXPECT_EQ(MakePlantModel(ParsePlantConfig("chen {}"), "p.textproto")->kind(), "chen");
  auto pendulum = MakePlantModel(ParsePlantConfig("ts_s: 0.001 pendulum {}"), "p.textproto");
  EXPECT_EQ(pendulum->kind(), "pendulum");
  EXPECT_TRUE(pendulum->takes_input());
}

TEST(MakePlantModel, NoModelIsARequiredFieldNamingTheFile) {
  try {
    MakePlantModel(ParsePlantConfig("ts_s: 0.001"), "plant-x.textproto");
    FAIL() << "no exception";
  } catch (const config::ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "plant-x.textproto: field \"model\": is required (set one of: chen { ... }, "
                 "pendulum { ... }, recorded { ... })");
  }
}

TEST(MakePlantModel, ANonFiniteParameterIsNamed) {
  try {
    MakePlantModel(ParsePlantConfig("chen { b: inf }"), "p.textproto");
    FAIL() << "no exception";
  } catch (const config::ConfigError& e) {
    EXPECT_STREQ(e.what(), "p.textproto: field \"chen.b\": value inf is not finite");
  }
}

TEST(MakePlantModel, TheGenericSensorModelDoesNotApplyToThePendulum) {
  try {
    MakePlantModel(ParsePlantConfig("noise { sigma: 0.01 } pendulum {}"), "p.textproto");
    FAIL() << "no exception";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("p.textproto: field \"noise.sigma\": value 0.01 does not apply to the pendulum", 0), 0u)
        << what;
  }
  EXPECT_THROW(MakePlantModel(ParsePlantConfig("noise { quantum: 0.001 } pendulum {}"), "p.textproto"),
               config::ConfigError);
}

}  // namespace
}  // namespace derivlab::plant

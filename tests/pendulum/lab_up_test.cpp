// deploy/lab/pendulum.textproto through `derivlab lab up` (DDS domain 78): the REALTIME lab with a
// 20 % actuator loss. Real time, so nothing about speed is asserted: every process ends cleanly,
// the diagnosis isolates and sizes the loss, the controller finishes its stabilisation and the
// monitor measured every variant.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "scenario_run.h"

namespace {

TEST(PendulumLab, DeploymentRunsDiagnosesAndStabilisesAtTheLabPace) {
  const auto out = std::filesystem::temp_directory_path() / "derivlab-pendulum-lab";
  std::filesystem::remove_all(out);
  const std::string cmd = "DERIVLAB_DOMAIN=78 " + std::string(DERIVLAB_BIN_DIR) + "/derivlab lab up " +
                          DERIVLAB_SOURCE_DIR + "/deploy/lab/pendulum.textproto --duration 20 --out " + out.string() +
                          " 2>&1";
  const derivlab::pendulum::CommandRun run = derivlab::pendulum::RunCommand(cmd);
  const std::string& text = run.out;
  EXPECT_EQ(run.code, 0) << text;
  EXPECT_NE(text.find("all processes ended cleanly"), std::string::npos) << text;
  // Real time: the commands are held, not stepped, so the estimate varies a little run to run.
  const std::string key = "fault report at t = -0.220 s: actuator (estimate ";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos) << text;
  EXPECT_NEAR(std::stod(text.substr(at + key.size(), 12)), 0.8, 0.02) << text.substr(at, 120);
  EXPECT_NE(text.find("finished in phase stabilise"), std::string::npos) << text;
  EXPECT_NE(text.find("MODE_STOP received"), std::string::npos) << text;
  EXPECT_NE(text.find("monitor final table (7 variant(s)"), std::string::npos) << text;
  EXPECT_TRUE(std::filesystem::exists(out / "report.json"));
}

}  // namespace

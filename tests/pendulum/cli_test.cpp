// Runs `derivlab scenario` as a user would and checks the report it prints.
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

struct CliRun {
  int code = -1;
  std::string out;
};

CliRun Derivlab(const std::string& args) {
  const std::string cmd = std::string(DERIVLAB_BIN_DIR) + "/derivlab " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string OutDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("derivlab-pendulum-cli-" + name);
  std::filesystem::remove_all(d);
  return d.string();
}

TEST(ScenarioCli, ActuatorLossIsFoundSizedAndCompensated) {
  const CliRun r = Derivlab("scenario --fault actuator:0.8 --json --no-plot --out " + OutDir("a08"));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fault_detected"], "actuator");
  EXPECT_NEAR(j["fault_estimate"].get<double>(), 0.8, 0.02);
  EXPECT_TRUE(j["success"].get<bool>());
  EXPECT_LT(std::abs(j["final_angle_rad"].get<double>()), 0.05);
  EXPECT_GT(j["cart_range_m"][0].get<double>(), -0.8);
  EXPECT_LT(j["cart_range_m"][1].get<double>(), 0.8);
  EXPECT_TRUE(j["residuals"]["r2"]["var_deviates"].get<bool>());
  EXPECT_GT(j["residuals"]["r2"]["predicted_var"].get<double>(), 0.0);
}

TEST(ScenarioCli, HealthyPlantReportsNoFaultAndNoEstimate) {
  const CliRun r = Derivlab("scenario --json --no-plot --seed 3 --out " + OutDir("none"));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fault_detected"], "none");
  EXPECT_FALSE(j.contains("fault_estimate"));
  EXPECT_TRUE(j["success"].get<bool>());
}

TEST(ScenarioCli, WithoutCompensationTheSwingUpFailsAndTheExitCodeSaysSo) {
  const CliRun r = Derivlab("scenario --fault actuator:0.8 --no-compensation --json --no-plot --out " +
                         OutDir("nocomp"));
  EXPECT_EQ(r.code, 1) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fault_detected"], "actuator");
  EXPECT_FALSE(j["success"].get<bool>());
}

TEST(ScenarioCli, TextReportWritesFiguresAndTheAbComparison) {
  const std::string dir = OutDir("text");
  const CliRun r = Derivlab("scenario --fault phi-offset:0.03 --ab --out " + dir);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("phi-offset"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("var r2: predicted"), std::string::npos);
  EXPECT_NE(r.out.find("M = j+1 = 2"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / "report.json"));
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / "fig3_residuals.csv"));
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / "fig5_trajectory.csv"));
}

TEST(ScenarioCli, DistributedRunFindsAndCompensatesTheFaultAcrossProcesses) {
  // derivlab-diagnosis and derivlab-controller as processes over DDS (domain 80), lockstep.
  const CliRun d = [] {
    const std::string cmd = "DERIVLAB_DOMAIN=80 " + std::string(DERIVLAB_BIN_DIR) +
                            "/derivlab scenario --distributed --fault x-offset:0.04 --json --no-plot --out " +
                            OutDir("dist") + " 2>&1";
    CliRun out;
    FILE* p = popen(cmd.c_str(), "r");
    std::array<char, 4096> buf{};
    while (p && fgets(buf.data(), buf.size(), p)) out.out += buf.data();
    const int status = p ? pclose(p) : -1;
    out.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return out;
  }();
  ASSERT_EQ(d.code, 0) << d.out;
  const auto j = nlohmann::json::parse(d.out);
  EXPECT_EQ(j["fault_detected"], "x-offset");
  EXPECT_NEAR(j["fault_estimate"].get<double>(), 0.04, 0.004);
  EXPECT_TRUE(j["success"].get<bool>());
  EXPECT_EQ(j["service_exit_codes"]["controller"], 0);
}

TEST(ScenarioCli, BadFaultFlagNamesTheFlagAndValue) {
  const CliRun r = Derivlab("scenario --fault actuator:abc --no-plot --out " + OutDir("bad"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--fault"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("abc"), std::string::npos) << r.out;
  const CliRun r2 = Derivlab("scenario --fault wobble:1 --no-plot --out " + OutDir("bad2"));
  EXPECT_EQ(r2.code, 2) << r2.out;
  EXPECT_NE(r2.out.find("wobble"), std::string::npos) << r2.out;
}

}  // namespace

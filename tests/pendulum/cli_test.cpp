// Runs `derivlab scenario` as a user would and checks the report it prints.
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scenario_run.h"

namespace {

using CliRun = derivlab::pendulum::CommandRun;

CliRun Derivlab(const std::string& args) {
  return derivlab::pendulum::RunCommand(std::string(DERIVLAB_BIN_DIR) + "/derivlab " + args + " 2>&1");
}

std::string OutDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("derivlab-pendulum-cli-" + name);
  std::filesystem::remove_all(d);
  return d.string();
}

TEST(ScenarioCli, ActuatorLossIsFoundSizedAndCompensated) {
  const CliRun r = Derivlab("scenario --in-process --fault actuator:0.8 --json --no-plot --out " + OutDir("a08"));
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
  const CliRun r = Derivlab("scenario --in-process --json --no-plot --seed 3 --out " + OutDir("none"));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fault_detected"], "none");
  EXPECT_FALSE(j.contains("fault_estimate"));
  EXPECT_TRUE(j["success"].get<bool>());
}

TEST(ScenarioCli, WithoutCompensationTheSwingUpFailsAndTheExitCodeSaysSo) {
  const CliRun r = Derivlab("scenario --in-process --fault actuator:0.8 --no-compensation --json --no-plot --out " +
                         OutDir("nocomp"));
  EXPECT_EQ(r.code, 1) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fault_detected"], "actuator");
  EXPECT_FALSE(j["success"].get<bool>());
}

TEST(ScenarioCli, ARailHitIsAFailureWithNoFiguresForTheMissingLastSeconds) {
  // A 50 % over-gain is found and sized, but the swing-up still drives the cart into the rail
  // at t = 4.3 s: the report has no "last 2 s" to speak of, and says so (null, not 0).
  const CliRun r = Derivlab("scenario --in-process --fault actuator:1.5 --json --no-plot --out " + OutDir("rail"));
  EXPECT_EQ(r.code, 1) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fault_detected"], "actuator");
  EXPECT_NEAR(j["fault_estimate"].get<double>(), 1.5, 0.05);
  EXPECT_FALSE(j["success"].get<bool>());
  EXPECT_TRUE(j["rail_hit"].get<bool>());
  EXPECT_NE(j["outcome"].get<std::string>().find("rail"), std::string::npos) << j["outcome"];
  EXPECT_TRUE(j["max_abs_angle_last_2s_rad"].is_null()) << j["max_abs_angle_last_2s_rad"];
}

TEST(ScenarioCli, TextReportWritesFiguresAndTheAbComparison) {
  const std::string dir = OutDir("text");
  const CliRun r = Derivlab("scenario --in-process --fault phi-offset:0.03 --ab --out " + dir);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("phi-offset"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("var r2: predicted"), std::string::npos);
  EXPECT_NE(r.out.find("M = j+1 = 2"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / "report.json"));
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / "fig3_residuals.csv"));
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / "fig5_trajectory.csv"));
}

TEST(ScenarioCli, DefaultRunIsDistributedAndFindsAndCompensatesTheFault) {
  // No --in-process: plant, estimators, diagnosis, controller as processes (domain 80, lockstep).
  const auto r = derivlab::pendulum::RunScenarioBinary("pendulum-cli-dist",
                                                       "--fault x-offset:0.04 --json --no-plot --domain 80");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NE(j["mode"].get<std::string>().find("distributed lockstep"), std::string::npos) << j["mode"];
  EXPECT_EQ(j["fault_detected"], "x-offset");
  EXPECT_NEAR(j["fault_estimate"].get<double>(), 0.04, 0.004);
  EXPECT_TRUE(j["success"].get<bool>());
  EXPECT_EQ(j["services"]["controller"]["exit_code"], 0);
  EXPECT_EQ(j["services"]["plant"]["exit_code"], 0);
  // Residual statistics with their fault-free predictions (x-offset: r2's variance stays put).
  EXPECT_GT(j["residuals"]["r2"]["predicted_var"].get<double>(), 0.0);
  EXPECT_FALSE(j["residuals"]["r2"]["var_deviates"].get<bool>());
  EXPECT_TRUE(j["residuals"]["x_dev"]["mean_deviates"].get<bool>());
  // derivlab-monitor measured each variant against the ground truth: Theorem 1's delay of
  // T/2 = 80 ms for the diagnosis' phi'' (M = j = 2, T = 0.16 s), none for the M = 2 velocities.
  ASSERT_TRUE(j.contains("monitor")) << j.dump();
  bool saw_phi = false, saw_vel = false;
  for (const auto& v : j["monitor"]) {
    if (v["id"] == "diag-phi") {
      saw_phi = true;
      EXPECT_NEAR(v["delay_measured_s"].get<double>(), 0.08, 0.008) << v;
    }
    if (v["id"] == "vel-x") {
      saw_vel = true;
      EXPECT_LT(std::abs(v["delay_measured_s"].get<double>()), 0.005) << v;
    }
  }
  EXPECT_TRUE(saw_phi && saw_vel) << j["monitor"];
  // Progress went to stderr, with the phases.
  EXPECT_NE(r.err.find("phase swing-up"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("phase stabilise"), std::string::npos) << r.err;
  for (const char* f : {"plant.log", "est.log", "est-backup.log", "diagnosis.log", "controller.log", "monitor.log",
                        "plant.textproto", "report.json", "fig3_residuals.csv", "fig4_phi_ddot.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(r.dir / f)) << f;
  }
}

TEST(ScenarioCli, DistributedTextReportWithFiguresAndTheDistributedAb) {
  const auto r = derivlab::pendulum::RunScenarioBinary("pendulum-cli-dist-ab", "--fault actuator:0.8 --ab --domain 81");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("derivlab-plant"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("decision: actuator"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("var r2: predicted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("M = j+1 = 2"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(std::ifstream(r.dir / "report.json"));
  ASSERT_TRUE(j.contains("ab"));
  // The A/B runs are distributed runs of their own, each with all its processes' logs.
  EXPECT_TRUE(std::filesystem::exists(r.dir / "ab-M1" / "controller.log"));
  EXPECT_TRUE(std::filesystem::exists(r.dir / "ab-M2" / "controller.log"));
  EXPECT_TRUE(j["ab"]["M_j_plus_1"]["success"].get<bool>()) << j["ab"];
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* f : {"fig3_residuals.png", "fig4_phi_ddot.png", "fig5_trajectory.png", "ab_velocity_order.png"}) {
      EXPECT_TRUE(std::filesystem::exists(r.dir / f)) << f;
    }
  }
}

TEST(ScenarioCli, DistributedLockstepIsTheSameExperimentAsTheInProcessOne) {
  // Lockstep makes the multi-process run deterministic: up to the diagnosis (the open-loop
  // side-step) the same seed gives the same measurements, estimates and residuals as the
  // in-process simulation (domain 82).
  const auto d = derivlab::pendulum::RunScenarioBinary("pendulum-cli-same-d",
                                                       "--fault phi-offset:0.02 --seed 5 --json --no-plot --domain 82");
  const auto p = derivlab::pendulum::RunScenarioBinary("pendulum-cli-same-p",
                                                       "--fault phi-offset:0.02 --seed 5 --json --no-plot --in-process");
  ASSERT_EQ(d.code, 0) << d.out << d.err;
  ASSERT_EQ(p.code, 0) << p.out << p.err;
  const auto jd = nlohmann::json::parse(d.out);
  const auto jp = nlohmann::json::parse(p.out);
  for (const char* r : {"r1", "r2", "x_dev", "phi_dev"}) {
    for (const char* s : {"mean", "var"}) {
      const double a = jd["residuals"][r][s].get<double>(), b = jp["residuals"][r][s].get<double>();
      EXPECT_NEAR(a, b, 1e-9 * (std::abs(b) + 1e-12)) << r << "." << s;
    }
  }
  EXPECT_DOUBLE_EQ(jd["fault_estimate"].get<double>(), jp["fault_estimate"].get<double>());
  // The closed loop after the decision is not bit-identical (the final angles differ by ~5e-5
  // rad: plant process and estimator service are not the library's loop), so only the
  // outcome is compared; the distributed run itself repeats exactly (see the next test).
  EXPECT_EQ(jd["success"], jp["success"]);
}

TEST(ScenarioCli, DistributedLockstepRunRepeatsExactly) {
  // Same seed, two runs across processes (domain 83): the controller answers the decision step
  // only with the report in hand, so even the closed loop after it is the same in both runs.
  auto run = [](const char* name) {
    const auto r = derivlab::pendulum::RunScenarioBinary(name, "--fault actuator:0.9 --seed 7 --json --no-plot "
                                                               "--no-monitor --domain 83");
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    return nlohmann::json::parse(r.out);
  };
  const auto a = run("pendulum-cli-rep-a");
  const auto b = run("pendulum-cli-rep-b");
  EXPECT_EQ(a["final_angle_rad"].get<double>(), b["final_angle_rad"].get<double>());
  EXPECT_EQ(a["cart_range_m"], b["cart_range_m"]);
  EXPECT_EQ(a["fault_estimate"].get<double>(), b["fault_estimate"].get<double>());
  EXPECT_EQ(a["residuals"]["r2"]["var"].get<double>(), b["residuals"]["r2"]["var"].get<double>());
}

TEST(ScenarioCli, BadDistributedFlagsNameTheFlagAndValue) {
  const CliRun r = Derivlab("scenario --domain 300 --no-plot --out " + OutDir("baddomain"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--domain 300"), std::string::npos) << r.out;
  const CliRun r2 = Derivlab("scenario --in-process --kill-primary-at 3 --no-plot --out " + OutDir("badkill"));
  EXPECT_EQ(r2.code, 2) << r2.out;
  EXPECT_NE(r2.out.find("--kill-primary-at"), std::string::npos) << r2.out;
  const CliRun r3 = Derivlab("scenario --kill-primary-at -1 --no-plot --out " + OutDir("badkill2"));
  EXPECT_EQ(r3.code, 2) << r3.out;
  EXPECT_NE(r3.out.find("-1"), std::string::npos) << r3.out;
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

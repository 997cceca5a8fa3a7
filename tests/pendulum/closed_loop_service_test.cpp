// The pendulum lab as separate processes in lockstep (DDS domains 66-77), through the real
// `derivlab scenario` binary: derivlab-plant (LOCKSTEP, the fault and the seed), two
// derivlab-estimator processes, derivlab-diagnosis and derivlab-controller; the CLI only
// listens. Each case is its own ctest test on its own domain, so they run in parallel.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scenario_run.h"

namespace derivlab::pendulum {
namespace {

using nlohmann::json;

/// Runs the scenario, asserts it printed one JSON object, returns it.
constexpr int j_any = -100;  ///< any exit code (the outcome is checked from the JSON)

json RunJson(const std::string& name, int domain, const std::string& args, int expect_code, ScenarioRun* run = nullptr) {
  ScenarioRun r = RunScenarioBinary("closed-loop-" + name, args + " --json --no-plot --seed 31 --domain " +
                                                               std::to_string(domain));
  if (expect_code != j_any) {
    EXPECT_EQ(r.code, expect_code) << r.out << "\n--- stderr ---\n" << r.err;
  }
  json j;
  try {
    j = json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not one JSON object on stdout: " << e.what() << "\n" << r.out << "\n--- stderr ---\n" << r.err;
  }
  if (run != nullptr) *run = r;
  return j;
}

struct LabCase {
  const char* fault;
  const char* kind;
  double size;
  int domain;
};

// Shown in test listings as the fault, not as the struct's bytes.
void PrintTo(const LabCase& c, std::ostream* os) { *os << c.fault; }

class ClosedLoopFaults : public ::testing::TestWithParam<LabCase> {};

TEST_P(ClosedLoopFaults, RightFaultRightSizeAndASuccessfulSwingUp) {
  const LabCase c = GetParam();
  const json j = RunJson("case-" + std::to_string(c.domain), c.domain, std::string("--fault ") + c.fault, 0);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["fault_detected"], c.kind);
  if (std::string(c.kind) == "none") {
    EXPECT_FALSE(j.contains("fault_estimate"));
  } else {
    const double ref = std::string(c.kind) == "actuator" ? std::abs(1.0 - c.size) : std::abs(c.size);
    ASSERT_TRUE(j.contains("fault_estimate"));
    EXPECT_NEAR(j["fault_estimate"].get<double>(), c.size, 0.1 * ref);
  }
  EXPECT_TRUE(j["success"].get<bool>()) << j["outcome"];
  EXPECT_FALSE(j["rail_hit"].get<bool>());
  EXPECT_LT(std::abs(j["final_angle_rad"].get<double>()), 0.05);
  EXPECT_LT(j["max_abs_angle_last_2s_rad"].get<double>(), 0.05);
  EXPECT_GT(j["cart_range_m"][0].get<double>(), -0.8);
  EXPECT_LT(j["cart_range_m"][1].get<double>(), 0.8);
  // Every process ended by itself (plant on MODE_STOP, diagnosis after its report, controller
  // after the stabilisation) or, the estimators, when stopped at the end.
  for (const char* s : {"plant", "est", "est-backup", "diagnosis", "controller", "monitor"}) {
    EXPECT_FALSE(j["services"][s]["failed"].get<bool>()) << s << ": " << j["services"][s]["how"];
  }
  EXPECT_EQ(j["plant_steps"], 9101);  // t = -2 .. 7.1 s at Ts = 1 ms, nothing lost
}

INSTANTIATE_TEST_SUITE_P(
    HealthyAndTwoSizesEach, ClosedLoopFaults,
    ::testing::Values(LabCase{"none", "none", 0.0, 66},
                      LabCase{"actuator:0.8", "actuator", 0.8, 67},
                      LabCase{"actuator:0.9", "actuator", 0.9, 68},
                      LabCase{"x-offset:0.03", "x-offset", 0.03, 69},
                      LabCase{"x-offset:-0.05", "x-offset", -0.05, 70},
                      LabCase{"phi-offset:0.02", "phi-offset", 0.02, 71},
                      LabCase{"phi-offset:-0.03", "phi-offset", -0.03, 72}),
    [](const auto& info) { return "domain" + std::to_string(info.param.domain); });

TEST(ClosedLoopServices, WithoutCompensationTheActuatorLossWrecksTheSwingUp) {
  const json j = RunJson("nocomp", 73, "--fault actuator:0.8 --no-compensation", 1);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["fault_detected"], "actuator");  // found, deliberately not compensated
  EXPECT_FALSE(j["success"].get<bool>());
  EXPECT_TRUE(j["rail_hit"].get<bool>() || j["max_abs_angle_last_2s_rad"].get<double>() >= 0.05);
}

TEST(ClosedLoopServices, RealtimePlantAtTheLabPaceIsDiagnosedAndRunsToTheEnd) {
  // --realtime: the plant free-runs at 1 ms per step (zero-order hold of the newest command), so
  // only what does not depend on the machine's speed is asserted: the fault found and sized
  // from the side-step, every step published, and the controller's MODE_STOP ending the plant.
  const json j = RunJson("realtime", 77, "--realtime --fault actuator:0.8", j_any);
  ASSERT_TRUE(j.is_object());
  EXPECT_NE(j["mode"].get<std::string>().find("real time"), std::string::npos) << j["mode"];
  EXPECT_EQ(j["fault_detected"], "actuator");
  EXPECT_NEAR(j["fault_estimate"].get<double>(), 0.8, 0.02);
  EXPECT_EQ(j["services"]["plant"]["exit_code"], 0) << j["services"];
  // The plant free-runs until the controller's MODE_STOP reaches it, a few steps after the
  // controller's last step (t = 7.1 s, step 9100) on a loaded machine: every step up to the end
  // was published without a gap, and perhaps a few more.
  EXPECT_GE(j["plant_steps"].get<std::uint64_t>(), 9101u);
  // The plant measured the closed loop (measurement k published -> the command for step k
  // received) for the commands it got, and the command's own delivery, which is the loop's
  // last hop: per command the loop is at least that hop, so every percentile is too.
  ASSERT_TRUE(j.contains("timing")) << j.dump();
  const json& loop = j["timing"]["plant"]["loop_latency"];
  const json& last = j["timing"]["plant"]["command_delivery"];
  ASSERT_TRUE(loop.is_object() && last.is_object()) << j["timing"].dump();
  EXPECT_EQ(loop["unit"], "us");
  EXPECT_GT(loop["count"].get<std::uint64_t>(), 0u);
  EXPECT_LE(loop["count"].get<std::uint64_t>(), j["plant_steps"].get<std::uint64_t>());
  EXPECT_EQ(loop["count"], last["count"]);
  EXPECT_LE(loop["p50"].get<double>(), loop["p99"].get<double>());
  EXPECT_LE(loop["p99"].get<double>(), loop["max"].get<double>());
  EXPECT_GE(loop["p50"].get<double>(), last["p50"].get<double>());
  EXPECT_GE(loop["max"].get<double>(), last["max"].get<double>());
}

TEST(ClosedLoopServices, KilledPrimaryEstimatorProcessSwitchesToTheBackupProcess) {
  // kill -9 of the estimator process hosting vel-x/vel-phi at plant time 3 s (scenario t = 1 s,
  // swing-up): the controller sees the DDS deadline miss (or lost liveliness) of the primary
  // instances and continues on vel-x-slow/vel-phi-slow from est-backup.
  ScenarioRun r;
  const json j = RunJson("backup", 74, "--kill-primary-at 3.0", 0, &r);
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j["success"].get<bool>()) << j["outcome"];
  EXPECT_EQ(j["services"]["est"]["signal"], 9);
  EXPECT_FALSE(j["services"]["est-backup"]["failed"].get<bool>());
  const std::string log = r.Log("controller");
  EXPECT_NE(log.find("switching to the backup variants vel-x-slow/vel-phi-slow"), std::string::npos) << log;
  EXPECT_TRUE(log.find("requested deadline") != std::string::npos || log.find("liveliness") != std::string::npos)
      << log;
}

TEST(ClosedLoopServices, KilledPrimaryWithoutBackupStopsSafely) {
  ScenarioRun r;
  const json j = RunJson("safestop", 75, "--kill-primary-at 3.0 --no-backup", 1, &r);
  ASSERT_TRUE(j.is_object());
  EXPECT_FALSE(j["success"].get<bool>());
  EXPECT_FALSE(j["rail_hit"].get<bool>());  // held still, not crashed into the rail
  EXPECT_EQ(j["services"]["controller"]["exit_code"], 1);
  EXPECT_EQ(j["services"]["plant"]["exit_code"], 0);  // the controller still ended the run
  const std::string log = r.Log("controller");
  EXPECT_NE(log.find("no backup left, safe stop"), std::string::npos) << log;
}

TEST(ClosedLoopServices, AFailingServiceIsNamedWithItsExitCodeAndLastLogLines) {
  // A copy of derivlab next to the real services, except for a derivlab-diagnosis that fails at
  // once: the scenario must say which process failed, how, and show its last log lines.
  namespace fs = std::filesystem;
  const fs::path bin = fs::temp_directory_path() / "derivlab-closed-loop-failbin";
  fs::remove_all(bin);
  fs::create_directories(bin);
  const fs::path real = DERIVLAB_BIN_DIR;
  fs::copy_file(real / "derivlab", bin / "derivlab");
  for (const char* s : {"derivlab-plant", "derivlab-estimator", "derivlab-controller", "derivlab-monitor"}) {
    fs::create_symlink(real / s, bin / s);
  }
  {
    std::ofstream f(bin / "derivlab-diagnosis");
    f << "#!/bin/sh\necho \"simulated diagnosis failure: cannot open the residual file\"\nexit 3\n";
  }
  fs::permissions(bin / "derivlab-diagnosis", fs::perms::owner_all);
  const fs::path out = fs::temp_directory_path() / "derivlab-closed-loop-fail";
  fs::remove_all(out);
  const std::string cmd = "DERIVLAB_DOMAIN=76 " + (bin / "derivlab").string() + " scenario --no-plot --out " +
                          out.string() + " 2>&1";
  const CommandRun run = RunCommand(cmd);
  const std::string& text = run.out;
  EXPECT_EQ(run.code, 1) << text;
  EXPECT_NE(text.find("diagnosis ended during start-up"), std::string::npos) << text;
  EXPECT_NE(text.find("exited with code 3"), std::string::npos) << text;
  EXPECT_NE(text.find("simulated diagnosis failure"), std::string::npos) << text;  // its last log line
}

TEST(ControllerService, BadDdsSettingsNameFileFieldAndValue) {
  // A requested deadline below the estimators' offered one would never match: refused at load.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "derivlab-controller-badcfg";
  fs::create_directories(dir);
  struct Case {
    const char* text;
    const char* field;
    const char* value;
  };
  for (const Case& c : {Case{"estimate_deadline_s: 0.01\n", "estimate_deadline_s", "0.01"},
                        Case{"report_due_t_s: 0.5\n", "report_due_t_s", "0.5"},
                        Case{"start_timeout_s: 0\n", "start_timeout_s", "0"}}) {
    const fs::path cfg = dir / (std::string(c.field) + ".textproto");
    std::ofstream(cfg) << "x_variant: \"vel-x\"\nphi_variant: \"vel-phi\"\n" << c.text;
    const std::string cmd = std::string(DERIVLAB_BIN_DIR) + "/derivlab-controller --config " + cfg.string() + " 2>&1";
    const CommandRun run = RunCommand(cmd);
    const std::string& text = run.out;
    EXPECT_EQ(run.code, 2) << text;
    EXPECT_NE(text.find(cfg.filename().string()), std::string::npos) << text;
    EXPECT_NE(text.find(c.field), std::string::npos) << text;
    EXPECT_NE(text.find(c.value), std::string::npos) << text;
  }
}

}  // namespace
}  // namespace derivlab::pendulum

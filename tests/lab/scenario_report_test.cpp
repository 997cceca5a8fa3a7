// lab::ScenarioReport from synthetic runs: the JSON and the text tell the same figures, a
// figure the run has none of is null (and "n/a"/"never" in the text), the fault-free
// variances come from the companion run, the distributed run's processes decide the verdict.
#include "derivlab/lab/scenario_report.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace derivlab::lab {
namespace {

namespace pd = derivlab::pendulum;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

pd::ResidualStats Stats(double mean, double var, bool deviates) {
  pd::ResidualStats s;
  s.samples = 1400;
  s.mean = mean;
  s.var = var;
  s.predicted_mean = mean / 10;
  s.predicted_var = var / 3;
  s.predicted_signal_var = var / 4;
  s.predicted_noise_var = var / 12;
  s.mean_threshold = 1e-3;
  s.var_threshold = var / 2;
  s.mean_deviates = deviates;
  s.var_deviates = deviates;
  return s;
}

/// A run that diagnosed an actuator fault of 0.81 and swung up.
pd::ScenarioResult ActuatorRun() {
  pd::ScenarioResult r;
  r.success = true;
  r.outcome = "success";
  r.report_received = true;
  r.report.valid = true;
  r.report.kind = pd::FaultKind::kActuator;
  r.report.estimate = 0.81;
  r.report.fa_hat_paper = 0.808;
  r.report.decided_at_s = -0.22;
  r.report.reason = "r1 mean deviates";
  r.report.r1 = Stats(0.089, 5.05e-5, true);
  r.report.r2 = Stats(5e-5, 2.99e-3, true);
  r.report.ex = Stats(0.075, 1e-8, true);
  r.report.ephi = Stats(1.4e-4, 2e-6, false);
  r.final_angle_rad = 1e-4;
  r.max_abs_angle_last_s_rad = 0.0011;
  r.cart_min_m = -0.217;
  r.cart_max_m = 0.6;
  r.events = {"t=-0.220 fault report: actuator", "t=+2.100 stabilise (LQR)"};
  r.side_step_summary = "side-step: converged";
  r.swing_up_summary = "swing-up: converged";
  return r;
}

/// The fault-free companion: other variances than the run's.
pd::ScenarioResult FaultFreeRun() {
  pd::ScenarioResult h = ActuatorRun();
  h.report.kind = pd::FaultKind::kNone;
  h.report.r1 = Stats(0.0, 1.257e-4, false);
  h.report.r1.predicted_var = 1.253e-4;
  h.report.r2 = Stats(0.0, 9.01e-4, false);
  h.report.r2.predicted_var = 7.803e-4;
  h.report.ex = Stats(0.0, 1.098e-8, false);
  h.report.ex.predicted_var = 1.083e-8;
  return h;
}

struct Fixture {
  pd::ScenarioResult run = ActuatorRun();
  pd::ScenarioResult fault_free = FaultFreeRun();
  ScenarioReportInputs in;
  Fixture() {
    in.fault_spec = "actuator:0.8";
    in.faults = pd::PendulumFaults::Parse("actuator:0.8");
    in.seed = 7;
    in.run = &run;
    in.fault_free = &fault_free;
    in.dir = "/reports/x";
  }
};

bool Has(const std::string& text, const std::string& line) { return text.find(line) != std::string::npos; }

TEST(ScenarioReport, JsonAndTextTellTheSameDecision) {
  Fixture f;
  const ScenarioReport rep = ScenarioReport::From(f.in);
  const nlohmann::json j = rep.ToJson();
  const std::string t = rep.ToText();
  EXPECT_EQ(j["mode"], "in-process lockstep");
  EXPECT_EQ(j["seed"], 7);
  EXPECT_EQ(j["fault_injected"], "actuator:0.8");
  EXPECT_EQ(j["fault_detected"], "actuator");
  EXPECT_EQ(j["fault_estimate"].get<double>(), 0.81);
  EXPECT_EQ(j["fault_true"].get<double>(), 0.8);
  EXPECT_EQ(j["fa_hat_eq43_as_printed"].get<double>(), 0.808);
  EXPECT_TRUE(Has(t, "(seed 7)\nfault injected: actuator f_a = 0.8; compensation on\n")) << t;
  EXPECT_TRUE(Has(t, "  decision: actuator, estimate 0.81 (true 0.8, error 5.0 % of the fault); "
                     "eq. (43) as printed gives 0.808\n")) << t;
  EXPECT_TRUE(Has(t, "diagnosis at t = -0.220 s")) << t;
  EXPECT_EQ(j["decision_t_s"].get<double>(), -0.22);
  // Each residual: the JSON member and the text row carry the same measured value.
  for (const auto& [key, row] : {std::pair{"r1", "r1 mean [m/s]"}, {"r2", "r2 mean"}, {"x_dev", "x_m-x* mean [m]"},
                                 {"phi_dev", "phi_m-phi* mean"}}) {
    const double mean = j["residuals"][key]["mean"].get<double>();
    char line[128];
    std::snprintf(line, sizeof line, "  %-18s %12.4e", row, mean);
    EXPECT_TRUE(Has(t, line)) << key << "\n" << t;
  }
  EXPECT_TRUE(Has(t, "outcome: SUCCESS (success)\n"));
  EXPECT_EQ(j["success"], true);
  EXPECT_TRUE(Has(t, "max |phi| over the last 2 s " + Fmt("%.4f", j["max_abs_angle_last_2s_rad"].get<double>())));
  EXPECT_EQ(j["events"].size(), 2u);
  EXPECT_TRUE(Has(t, "events:\n  t=-0.220 fault report: actuator\n  t=+2.100 stabilise (LQR)\n"));
  EXPECT_TRUE(rep.Passed());
  EXPECT_FALSE(j.contains("services"));
  EXPECT_FALSE(j.contains("ab"));
}

TEST(ScenarioReport, FaultFreeVariancesComeFromTheCompanionRun) {
  Fixture f;
  const ScenarioReport rep = ScenarioReport::From(f.in);
  const nlohmann::json v = rep.ToJson()["fault_free_variance"];
  const std::string t = rep.ToText();
  ASSERT_EQ(v.size(), 3u);  // r1, r2, x_dev; no phi_dev
  EXPECT_EQ(v["r1"]["measured"].get<double>(), 1.257e-4);
  EXPECT_EQ(v["r2"]["predicted"].get<double>(), 7.803e-4);
  EXPECT_EQ(v["x_dev"]["measured"].get<double>(), 1.098e-8);
  EXPECT_TRUE(Has(t, "(fault-free companion run, same seed):\n"
                     "    var r1: predicted 1.253e-04  measured 1.257e-04\n"
                     "    var r2: predicted 7.803e-04  measured 9.010e-04   (paper:")) << t;
  EXPECT_TRUE(Has(t, "    var x_m-x*: predicted 1.083e-08  measured 1.098e-08\n")) << t;
}

TEST(ScenarioReport, FiguresTheRunHasNoneOfAreNull) {
  Fixture f;
  f.run.success = false;
  f.run.outcome = "rail hit";
  f.run.max_abs_angle_last_s_rad = kNaN;
  pd::ScenarioResult m1 = f.run, m2 = f.run;
  m1.kick_recovery_s = kNaN;
  m1.rms_angle_last_s_rad = kNaN;
  m1.settle_time_s = kNaN;
  m2.kick_recovery_s = 0.35;
  m2.settle_time_s = 1.2;
  f.in.ab_m_j = &m1;
  f.in.ab_m_j_plus_1 = &m2;
  const ScenarioReport rep = ScenarioReport::From(f.in);
  const nlohmann::json j = rep.ToJson();
  const std::string t = rep.ToText();
  EXPECT_TRUE(j["max_abs_angle_last_2s_rad"].is_null());
  EXPECT_TRUE(Has(t, "max |phi| over the last 2 s n/a (the run ended before them)")) << t;
  EXPECT_TRUE(j["ab"]["M_j"]["recovery_after_tap_s"].is_null());
  EXPECT_TRUE(j["ab"]["M_j"]["rms_angle_last_2s_rad"].is_null());
  EXPECT_TRUE(j["ab"]["M_j"]["settle_time_after_lqr_start_s"].is_null());
  EXPECT_EQ(j["ab"]["M_j_plus_1"]["recovery_after_tap_s"].get<double>(), 0.35);
  EXPECT_EQ(j["ab"]["tap_rad_s"].get<double>(), 1.0);
  // The in-process A/B taps the pole: the text shows the recovery after the tap.
  EXPECT_TRUE(Has(t, "recovery(|phi|<0.01)")) << t;
  EXPECT_TRUE(Has(t, "     never s ")) << t;
  EXPECT_TRUE(Has(t, "        0.350 s ")) << t;
  EXPECT_FALSE(rep.Passed());
  EXPECT_TRUE(Has(t, "outcome: FAILURE (rail hit)\n"));
  // The JSON writer writes null, never a NaN.
  EXPECT_EQ(j.dump().find("NaN"), std::string::npos);
}

TEST(ScenarioReport, DistributedRunReportsItsProcesses) {
  Fixture f;
  DistributedResult d;
  d.result = f.run;
  d.have_report = false;
  d.wall_s = 12.5;
  d.steps = 9001;
  ServiceOutcome plant{"derivlab-plant", 0, 0, false, "derivlab-plant: exit 0", {}};
  ServiceOutcome ctl{"derivlab-controller", -1, 9, true, "derivlab-controller: killed by signal 9", {}};
  d.services = {plant, ctl};
  d.failed_service = "derivlab-controller: killed by signal 9";
  d.monitor_note = "no monitor table: derivlab-monitor did not run";
  pd::ScenarioResult m1 = f.run, m2 = f.run;
  f.in.ab_m_j = &m1;
  f.in.ab_m_j_plus_1 = &m2;
  f.in.processes = ProcessRuns{&d, nullptr, nullptr, 155, false, true, "/reports/x"};
  const ScenarioReport rep = ScenarioReport::From(f.in);
  const nlohmann::json j = rep.ToJson();
  const std::string t = rep.ToText();
  EXPECT_EQ(j["fault_detected"], "no report");  // the diagnosis process published none
  EXPECT_EQ(j["fault_report_received"], false);
  EXPECT_EQ(j["domain"], 155);
  EXPECT_EQ(j["plant_steps"], 9001);
  EXPECT_EQ(j["services"]["derivlab-controller"]["signal"], 9);
  EXPECT_EQ(j["services"]["derivlab-controller"]["failed"], true);
  EXPECT_EQ(j["failed_service"], d.failed_service);
  EXPECT_FALSE(j.contains("monitor"));
  EXPECT_TRUE(j["ab"]["tap_rad_s"].is_null());  // the plant process has no tap input
  EXPECT_TRUE(Has(t, "settled(|phi|<0.05)")) << t;
  EXPECT_TRUE(Has(t, "processes (logs and configs in /reports/x):\n  derivlab-plant: exit 0\n"
                     "  derivlab-controller: killed by signal 9\n  9001 plant steps in 12.5 s wall time\n"
                     "FAILED: derivlab-controller: killed by signal 9\n"
                     "no monitor table: derivlab-monitor did not run\n")) << t;
  EXPECT_EQ(j["mode"], "distributed lockstep: derivlab-plant, derivlab-estimator x2, derivlab-diagnosis, "
                       "derivlab-controller as processes over DDS domain 155");
  EXPECT_TRUE(Has(t, "derivlab scenario (seed 7): " + j["mode"].get<std::string>() + "\n"));
  // The swing-up succeeded, but a process failed: the run did not pass.
  EXPECT_TRUE(rep.success);
  EXPECT_FALSE(rep.Passed());
}

TEST(ScenarioReport, ARealTimeRunReportsTheServicesTimingALockstepOneDoesNot) {
  Fixture f;
  DistributedResult d;
  d.result = f.run;
  d.steps = 9101;
  monitor::TimingFigures age;
  age.source = "plant";
  age.quantity = "command_age";
  age.unit = "steps";
  age.count = 9100;
  age.p50 = 0;
  age.p90 = 3;
  age.p99 = 40;
  age.p999 = 70;
  age.max = 78;
  age.steps = {5696, 3404, 0, 0};
  monitor::TimingFigures est;
  est.source = "controller";
  est.quantity = "estimate_age";
  est.unit = "ms";
  est.count = 9101;
  est.p50 = 0.6;
  est.p90 = 2.3;
  est.p99 = 28.5;
  est.p999 = 69.4;
  est.max = std::numeric_limits<double>::quiet_NaN();
  d.timing = {age, est};
  f.in.processes = ProcessRuns{&d, nullptr, nullptr, 155, true, true, "/reports/x"};
  const ScenarioReport rep = ScenarioReport::From(f.in);
  const nlohmann::json j = rep.ToJson();
  EXPECT_EQ(j["timing"]["plant"]["command_age"]["unit"], "steps");
  EXPECT_EQ(j["timing"]["plant"]["command_age"]["p99_9"], 70.0);
  EXPECT_EQ(j["timing"]["plant"]["command_age"]["steps_planned"], 3404);
  EXPECT_EQ(j["timing"]["controller"]["estimate_age"]["p50"], 0.6);
  EXPECT_TRUE(j["timing"]["controller"]["estimate_age"]["max"].is_null());
  EXPECT_FALSE(j["timing"]["controller"]["estimate_age"].contains("steps_own"));
  EXPECT_TRUE(Has(rep.ToText(), "  timing of plant: command_age [steps]: n = 9100, p50 0, p90 3, p99 40, p99.9 70, "
                                "max 78; steps applied: 5696 own command, 3404 planned, 0 held, 0 with u = 0\n"))
      << rep.ToText();
  // Lockstep: the plant waits for every command; its JSON stays as it was.
  f.in.processes = ProcessRuns{&d, nullptr, nullptr, 155, false, true, "/reports/x"};
  EXPECT_FALSE(ScenarioReport::From(f.in).ToJson().contains("timing"));
}

TEST(ScenarioReport, RefusesMissingRuns) {
  Fixture f;
  ScenarioReportInputs in = f.in;
  in.fault_free = nullptr;
  EXPECT_THROW(ScenarioReport::From(in), std::invalid_argument);
  in = f.in;
  in.run = nullptr;
  EXPECT_THROW(ScenarioReport::From(in), std::invalid_argument);
  in = f.in;
  in.ab_m_j = &f.run;  // without its M = j + 1 partner
  EXPECT_THROW(ScenarioReport::From(in), std::invalid_argument);
}

TEST(ScenarioReport, WritesTheFilesItLists) {
  Fixture f;
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "scenario_report_test";
  std::filesystem::create_directories(dir);
  f.in.dir = dir;
  f.in.plots = false;
  const ScenarioReport rep = WriteScenarioReport(f.in);
  ASSERT_EQ(rep.files.size(), 3u);  // Fig. 3, 4 and 5 as CSV
  for (const auto& file : rep.files) EXPECT_TRUE(std::filesystem::exists(file)) << file;
  EXPECT_EQ(rep.plot_note, "plots skipped (--no-plot)");
  std::ifstream js(dir / "report.json");
  EXPECT_EQ(nlohmann::json::parse(js), rep.ToJson());
  std::ifstream tx(dir / "report.txt");
  std::stringstream text;
  text << tx.rdbuf();
  EXPECT_EQ(text.str(), rep.ToText());
  EXPECT_TRUE(Has(text.str(), "files: " + rep.files[0] + " " + rep.files[1] + " " + rep.files[2] + " " +
                                  (dir / "report.json").string() + "\nnote: plots skipped (--no-plot)\n"));
  EXPECT_EQ(rep.ToJson()["files"].size(), 3u);
}

}  // namespace
}  // namespace derivlab::lab

// lab::RunDistributedScenario called as a library: every service a process on loopback DDS
// (domain 79), the run's outcome taken from DDS (LabEvents, fault report, commands, the
// monitor's variant summaries), not from logs or files.
#include "derivlab/lab/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

namespace derivlab::lab {
namespace {

namespace fs = std::filesystem;

bool Has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(DistributedScenario, ALockstepRunIsDiagnosedScoredAndItsEventsComeFromDds) {
  DistributedSpec spec;
  spec.scenario.plant.faults.actuator_gain = 0.8;
  spec.domain = 79;
  spec.dir = fs::temp_directory_path() / "derivlab-lab-scenario-test";
  fs::remove_all(spec.dir);
  fs::create_directories(spec.dir);
  spec.bin_dir = DERIVLAB_BIN_DIR;
  spec.monitor = true;
  spec.monitor_plots = false;
  spec.progress = false;
  const DistributedResult d = RunDistributedScenario(spec, pendulum::DesignLab(pendulum::PendulumParams{}));
  ASSERT_TRUE(d.failed_service.empty()) << d.failed_service;
  EXPECT_EQ(d.steps, 9101u);  // lockstep: t = -2 .. 7.1 s, every step
  ASSERT_TRUE(d.have_report);
  EXPECT_EQ(d.service_report.kind, pendulum::FaultKind::kActuator);
  EXPECT_NEAR(d.service_report.estimate, 0.8, 0.02);
  const pendulum::ScenarioResult& r = d.result;
  EXPECT_TRUE(r.success) << r.outcome;
  EXPECT_FALSE(r.rail_hit);
  // The controller's own timeline, as it published it on derivlab/lab_event.
  EXPECT_TRUE(Has(r.events, "controller: t=+0.000 swing-up")) << ::testing::PrintToString(r.events);
  EXPECT_TRUE(Has(r.events, "controller: t=+2.100 stabilise (LQR)")) << ::testing::PrintToString(r.events);
  EXPECT_TRUE(Has(r.events, "controller: finished in phase stabilise after 9101 commands"))
      << ::testing::PrintToString(r.events);
  // Every config the run wrote is the protobuf text of its message, and every process ended.
  for (const char* f : {"plant.textproto", "est.textproto", "est-backup.textproto", "diagnosis.textproto",
                        "controller.textproto"}) {
    EXPECT_TRUE(fs::exists(spec.dir / f)) << f;
  }
  for (const auto& s : d.services) EXPECT_FALSE(s.failed) << s.name << ": " << s.description;

  // The monitor's table, heard on derivlab/variant_summary: its final summary of every variant
  // the estimators host, sorted by id, each measured over the whole lockstep run.
  EXPECT_EQ(d.monitor_note, "");
  std::vector<std::string> ids;
  for (const auto& m : d.monitored) ids.push_back(m.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"diag-phi", "diag-x", "fig4-phi", "vel-phi", "vel-phi-slow", "vel-x",
                                           "vel-x-slow"}));
  for (const MonitoredVariant& m : d.monitored) {
    SCOPED_TRACE(m.id);
    EXPECT_EQ(m.received, 9101u);  // one estimate per plant step
    EXPECT_TRUE(m.channel == "x" || m.channel == "phi") << m.channel;
    EXPECT_TRUE(m.deriv == 1 || m.deriv == 2) << m.deriv;
    EXPECT_GE(m.order, m.deriv);
    EXPECT_GT(m.window_s, 0.0);
    EXPECT_TRUE(std::isfinite(m.rmse) && m.rmse > 0.0) << m.rmse;
    EXPECT_TRUE(std::isfinite(m.noise_std_measured) && m.noise_std_measured > 0.0) << m.noise_std_measured;
    ASSERT_TRUE(std::isfinite(m.delay_measured_s));
    ASSERT_TRUE(std::isfinite(m.delay_predicted_s));
    // Theorem 1: the measured delay is the design's (a few samples of 1 ms on a fitted signal).
    EXPECT_NEAR(m.delay_measured_s, m.delay_predicted_s, 0.015);
  }
  // diag-phi: phi'' with M = 2 over 160 ms lags by T/2.
  const auto diag_phi = std::find_if(d.monitored.begin(), d.monitored.end(),
                                     [](const MonitoredVariant& m) { return m.id == "diag-phi"; });
  ASSERT_NE(diag_phi, d.monitored.end());
  EXPECT_EQ(diag_phi->channel, "phi");
  EXPECT_EQ(diag_phi->deriv, 2);
  EXPECT_EQ(diag_phi->order, 2);
  EXPECT_NEAR(diag_phi->window_s, 0.16, 1e-12);
  EXPECT_NEAR(diag_phi->delay_predicted_s, 0.08, 1e-9);
  fs::remove_all(spec.dir);
}

}  // namespace
}  // namespace derivlab::lab

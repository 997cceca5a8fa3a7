// The configs a distributed scenario run writes: the services' own schemas, in text format,
// with the values that decide the run.
#include "derivlab/lab/scenario_configs.h"

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <string>

namespace derivlab::lab {
namespace {

template <class M>
M Reparsed(const M& m) {
  M back;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(ConfigText(m), &back));
  return back;
}

DistributedSpec Spec() {
  DistributedSpec s;
  s.scenario.plant.faults = pendulum::PendulumFaults::Parse("actuator:0.8");
  s.scenario.plant.sensors.seed = 7;
  s.dir = "/tmp/run";
  return s;
}

TEST(ScenarioConfigs, PlantCarriesTheFaultSeedAndReaderCounts) {
  const auto p = Reparsed(PlantConfigFor(Spec(), 5, 2));
  EXPECT_EQ(p.pacing(), config::LOCKSTEP);
  EXPECT_EQ(p.noise().seed(), 7u);
  EXPECT_EQ(p.wait_for_subscribers(), 5u);
  EXPECT_EQ(p.wait_for_truth_subscribers(), 2u);
  ASSERT_TRUE(p.has_pendulum());
  EXPECT_DOUBLE_EQ(p.pendulum().actuator_gain(), 0.8);
  EXPECT_FALSE(p.pendulum().has_x_offset_m()) << "a healthy part is left at the model's default";
  EXPECT_DOUBLE_EQ(p.duration_s(), 12.0);
}

TEST(ScenarioConfigs, RealtimeChangesPacingAndTheControllersReportWait) {
  DistributedSpec s = Spec();
  s.realtime = true;
  EXPECT_EQ(Reparsed(PlantConfigFor(s, 5, 1)).pacing(), config::REALTIME);
  const auto c = Reparsed(ControllerConfigFor(s));
  EXPECT_DOUBLE_EQ(c.report_wait_s(), 0.0);
  EXPECT_FALSE(c.has_report_due_t_s());
  EXPECT_FALSE(Reparsed(EstimatorConfigFor(s)).lossless());
}

TEST(ScenarioConfigs, EstimatorHasTheDiagnosisVelocityAndFigureVariants) {
  DistributedSpec s = Spec();
  s.velocity_order = 1;
  s.velocity_window_s = 0.03;
  const auto e = Reparsed(EstimatorConfigFor(s));
  ASSERT_EQ(e.variant_size(), 5);
  EXPECT_EQ(e.variant(0).id(), "diag-x");
  EXPECT_DOUBLE_EQ(e.variant(1).window_s(), 0.16);
  EXPECT_EQ(e.variant(2).id(), "vel-x");
  EXPECT_EQ(e.variant(2).order(), 1u);
  EXPECT_DOUBLE_EQ(e.variant(3).window_s(), 0.03);
  EXPECT_EQ(e.variant(4).id(), "fig4-phi");
  EXPECT_TRUE(e.lossless());
  const auto b = Reparsed(BackupEstimatorConfigFor(s));
  ASSERT_EQ(b.variant_size(), 2);
  EXPECT_EQ(b.variant(1).id(), "vel-phi-slow");
}

TEST(ScenarioConfigs, ControllerWithoutBackupWaitsForOneEstimator) {
  DistributedSpec s = Spec();
  s.backup = false;
  s.scenario.controller.compensate = false;
  const auto c = Reparsed(ControllerConfigFor(s));
  EXPECT_TRUE(c.backup_x_variant().empty());
  EXPECT_EQ(c.wait_for_estimate_writers(), 1u);
  ASSERT_TRUE(c.has_compensate());
  EXPECT_FALSE(c.compensate());
  EXPECT_DOUBLE_EQ(c.report_due_t_s(), -0.22);
}

TEST(ScenarioConfigs, DiagnosisAndMonitor) {
  const auto d = Reparsed(DiagnosisConfigFor(Spec()));
  EXPECT_EQ(d.x_variant(), "diag-x");
  EXPECT_TRUE(d.exit_after_report());
  const auto m = Reparsed(MonitorConfigFor(Spec()));
  EXPECT_EQ(m.out(), "/tmp/run/monitor");
  EXPECT_FALSE(m.plots());
  EXPECT_TRUE(m.has_print_table());
}

TEST(ScenarioConfigs, ConfigTextNamesTheProgramThatWroteIt) {
  EXPECT_EQ(ConfigText(DiagnosisConfigFor(Spec())).rfind("# written by derivlab scenario\n", 0), 0u);
}

}  // namespace
}  // namespace derivlab::lab

// lab::RunDistributedScenario called as a library: every service a process on loopback DDS
// (domain 79), the run's outcome taken from DDS (LabEvents, fault report, commands), not logs.
#include "derivlab/lab/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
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
  spec.monitor = false;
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
  fs::remove_all(spec.dir);
}

}  // namespace
}  // namespace derivlab::lab

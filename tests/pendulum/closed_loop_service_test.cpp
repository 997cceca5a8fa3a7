// The pendulum lab as separate processes in lockstep (DDS domains 70-79): this test process is
// the plant (the pendulum library) and the estimator bank (StreamingEstimators publishing on
// derivlab/estimate); derivlab-diagnosis and derivlab-controller are real processes. The plant
// advances one step when the controller's command for that step has arrived.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.h"
#include "derivlab/dds/qos.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/msg/topics.h"
#include "derivlab/pendulum/model.h"

namespace derivlab::pendulum {
namespace {

const char* kDiagnosisConfig = R"(x_variant: "diag-x"
phi_variant: "diag-phi"
time_offset_s: -2.0
duration_s: 300
)";

std::string ControllerConfig(bool backup, bool compensate) {
  std::string c = std::string("compensate: ") + (compensate ? "true" : "false") + "\n" + "x_variant: \"vel-x\"\nphi_variant: \"vel-phi\"\ntime_offset_s: -2.0\n"
                  "estimate_timeout_s: 0.5\nreport_wait_s: 20\nduration_s: 300\n";
  if (backup) c += "backup_x_variant: \"vel-x-slow\"\nbackup_phi_variant: \"vel-phi-slow\"\n";
  return c;
}

struct Variant {
  const char* id;
  const char* channel;
  int deriv;
  StreamConfig stream;
};

struct Outcome {
  bool got_stop = false;
  bool rail_hit = false;
  bool timed_out = false;
  double max_abs_phi_last_2s = 0.0;
  double cart_min = 0.0, cart_max = 0.0;
  std::optional<derivlab_msg_FaultReport> report;
  int diagnosis_exit = -1, controller_exit = -1;
  std::uint64_t steps = 0;
};

Outcome RunLab(const PendulumFaults& faults, int domain, const std::string& name, bool backup,
               double primary_lost_at_s, bool compensate = true) {
  const auto dir = std::filesystem::temp_directory_path() / ("derivlab-closed-loop-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "diagnosis.textproto") << kDiagnosisConfig;
  std::ofstream(dir / "controller.textproto") << ControllerConfig(backup, compensate);
  const std::string bin = DERIVLAB_BIN_DIR;
  Child diagnosis(bin + "/derivlab-diagnosis", (dir / "diagnosis.textproto").string(), domain,
                  (dir / "diagnosis.log").string());
  Child controller(bin + "/derivlab-controller", (dir / "controller.textproto").string(), domain,
                   (dir / "controller.log").string());

  dds::Participant p(domain);
  dds::Writer<derivlab_msg_Measurement> meas(p, dds::SensorStreamQos(1e-3, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_Estimate> est(p, dds::EstimateQos(1e-3, dds::Delivery::kLossless));
  dds::Reader<derivlab_msg_ControlCommand> commands(p, dds::CommandQos(10.0));
  dds::Reader<derivlab_msg_FaultReport> reports(p, dds::ControlQos());
  Outcome o;
  EXPECT_TRUE(meas.WaitForReaders(2, 60.0)) << "diagnosis and controller did not subscribe";
  EXPECT_TRUE(est.WaitForReaders(2, 60.0));
  EXPECT_TRUE(commands.WaitForWriters(1, 60.0));

  PlantConfig pc;
  pc.faults = faults;
  pc.sensors.seed = 31;
  pc.initial.t_s = -2.0;
  pc.initial.x_m = 0.6;
  PendulumPlant plant(pc);
  std::vector<Variant> variants{
      {"diag-x", "x", 1, {2, 160, 1e-3, EvalPoint::End()}},   {"diag-phi", "phi", 2, {2, 160, 1e-3, EvalPoint::End()}},
      {"vel-x", "x", 1, {2, 50, 1e-3, EvalPoint::End()}},     {"vel-phi", "phi", 1, {2, 50, 1e-3, EvalPoint::End()}},
      {"vel-x-slow", "x", 1, {2, 80, 1e-3, EvalPoint::End()}}, {"vel-phi-slow", "phi", 1, {2, 80, 1e-3, EvalPoint::End()}}};
  std::vector<StreamingEstimator> bank;
  for (const auto& v : variants) bank.emplace_back(v.stream);
  const double t_end = 2.1 + 5.0;
  o.cart_min = o.cart_max = plant.truth().x_m;
  for (std::uint64_t k = 0;; ++k) {
    const Measurement m = plant.Measure();
    const double t_plant = static_cast<double>(k) * 1e-3;
    derivlab_msg_Measurement mm{};
    msg::SetName(mm.source, "plant");
    mm.seq = k;
    mm.t_s = t_plant;
    mm.ts_s = 1e-3;
    mm.count = 2;
    msg::SetName(mm.channels[0].name, "x");
    mm.channels[0].value = m.x_m;
    msg::SetName(mm.channels[1].name, "phi");
    mm.channels[1].value = m.phi_rad;
    meas.Write(mm);
    for (std::size_t i = 0; i < variants.size(); ++i) {
      const Estimate& e = bank[i].Update(m.t_s, variants[i].channel[0] == 'x' ? m.x_m : m.phi_rad);
      const bool primary = i == 2 || i == 3;
      if (primary && std::isfinite(primary_lost_at_s) && m.t_s >= primary_lost_at_s) continue;  // lost
      derivlab_msg_Estimate s{};
      msg::SetName(s.variant_id, variants[i].id);
      msg::SetName(s.channel, variants[i].channel);
      msg::SetName(s.source, "plant");
      s.seq = k + 1;
      s.source_seq = k;
      s.sample_t_s = t_plant;
      s.eval_t_s = t_plant;
      s.deriv = static_cast<std::uint8_t>(variants[i].deriv);
      s.order = 2;
      s.window_s = variants[i].stream.n * 1e-3;
      for (int j = 0; j <= 2; ++j) s.d[j] = e.d[j];
      s.value = e.d[variants[i].deriv];
      s.status = e.ready() ? derivlab_msg_ESTIMATE_READY : derivlab_msg_ESTIMATE_NOT_READY;
      est.Write(s);
    }
    // Lockstep: wait for the command of step k.
    std::optional<derivlab_msg_ControlCommand> cmd;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!cmd && std::chrono::steady_clock::now() < deadline) {
      commands.Take([&](const derivlab_msg_ControlCommand& c, const dds::SampleInfo& info) {
        if (info.valid_data && c.step == k) cmd = c;
      });
      if (!cmd) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    reports.Take([&](const derivlab_msg_FaultReport& r, const dds::SampleInfo& info) {
      if (info.valid_data) o.report = r;
    });
    if (!cmd) {
      o.timed_out = true;
      break;
    }
    o.steps = k + 1;
    if (m.t_s >= t_end - 2.0 - 1e-9) {
      o.max_abs_phi_last_2s = std::max(o.max_abs_phi_last_2s, std::abs(WrapAngle(plant.truth().phi_rad)));
    }
    if (cmd->mode == derivlab_msg_MODE_STOP) {
      o.got_stop = true;
      break;
    }
    if (plant.Step({cmd->u, cmd->u_dot}) == StepStatus::kRailHit) {
      o.rail_hit = true;
      break;
    }
    o.cart_min = std::min(o.cart_min, plant.truth().x_m);
    o.cart_max = std::max(o.cart_max, plant.truth().x_m);
  }
  // A controller whose plant stopped early waits for samples that never come: stop it soon.
  o.controller_exit = controller.Wait(o.got_stop ? 30.0 : 3.0);
  o.diagnosis_exit = diagnosis.Wait(o.report ? 30.0 : 3.0);
  return o;
}

TEST(ClosedLoopServices, ActuatorLossIsCompensatedAcrossProcesses) {
  PendulumFaults f;
  f.actuator_gain = 0.8;
  const Outcome o = RunLab(f, 70, "actuator", true, NAN);
  ASSERT_TRUE(o.report.has_value());
  EXPECT_EQ(o.report->kind, derivlab_msg_FAULT_ACTUATOR);
  EXPECT_NEAR(o.report->estimate, 0.8, 0.02);
  EXPECT_TRUE(o.got_stop) << "steps " << o.steps << (o.timed_out ? " (timed out)" : "");
  EXPECT_FALSE(o.rail_hit);
  EXPECT_LT(o.max_abs_phi_last_2s, 0.05);
  EXPECT_EQ(o.controller_exit, 0);
  EXPECT_EQ(o.diagnosis_exit, 0);
}

struct LabCase {
  const char* fault;
  int kind;
  double size;
  int domain;
};

class ClosedLoopFaults : public ::testing::TestWithParam<LabCase> {};

TEST_P(ClosedLoopFaults, RightFaultRightSizeAndASuccessfulSwingUp) {
  const LabCase c = GetParam();
  const PendulumFaults f = PendulumFaults::Parse(c.fault);
  std::string name = std::string("case-") + std::to_string(c.domain);
  const Outcome o = RunLab(f, c.domain, name, true, NAN);
  ASSERT_TRUE(o.report.has_value());
  EXPECT_EQ(o.report->kind, c.kind);
  if (c.kind != derivlab_msg_FAULT_NONE) {
    const double ref = c.kind == derivlab_msg_FAULT_ACTUATOR ? std::abs(1.0 - c.size) : std::abs(c.size);
    EXPECT_NEAR(o.report->estimate, c.size, 0.1 * ref);
  }
  EXPECT_TRUE(o.got_stop) << "steps " << o.steps;
  EXPECT_FALSE(o.rail_hit);
  EXPECT_LT(o.max_abs_phi_last_2s, 0.05);
  EXPECT_EQ(o.controller_exit, 0);
}

INSTANTIATE_TEST_SUITE_P(
    HealthyAndTwoSizesEach, ClosedLoopFaults,
    ::testing::Values(LabCase{"none", derivlab_msg_FAULT_NONE, 0.0, 74},
                      LabCase{"actuator:0.9", derivlab_msg_FAULT_ACTUATOR, 0.9, 75},
                      LabCase{"x-offset:0.03", derivlab_msg_FAULT_X_OFFSET, 0.03, 76},
                      LabCase{"x-offset:-0.05", derivlab_msg_FAULT_X_OFFSET, -0.05, 77},
                      LabCase{"phi-offset:0.02", derivlab_msg_FAULT_PHI_OFFSET, 0.02, 78}),
    [](const auto& info) { return "domain" + std::to_string(info.param.domain); });

TEST(ClosedLoopServices, WithoutCompensationTheActuatorLossWrecksTheSwingUp) {
  PendulumFaults f;
  f.actuator_gain = 0.8;
  const Outcome o = RunLab(f, 79, "nocomp", true, NAN, false);
  ASSERT_TRUE(o.report.has_value());
  EXPECT_EQ(o.report->kind, derivlab_msg_FAULT_ACTUATOR);  // found, deliberately not compensated
  EXPECT_TRUE(o.rail_hit || o.max_abs_phi_last_2s >= 0.05);
}

TEST(ClosedLoopServices, AngleOffsetIsCompensatedAcrossProcesses) {
  PendulumFaults f;
  f.phi_offset_rad = -0.03;
  const Outcome o = RunLab(f, 71, "phi", true, NAN);
  ASSERT_TRUE(o.report.has_value());
  EXPECT_EQ(o.report->kind, derivlab_msg_FAULT_PHI_OFFSET);
  EXPECT_NEAR(o.report->estimate, -0.03, 0.003);
  EXPECT_TRUE(o.got_stop);
  EXPECT_LT(o.max_abs_phi_last_2s, 0.05);
}

TEST(ClosedLoopServices, LostPrimaryVariantSwitchesToTheBackup) {
  const Outcome o = RunLab(PendulumFaults{}, 72, "backup", true, 3.0);
  EXPECT_TRUE(o.got_stop) << "steps " << o.steps;
  EXPECT_LT(o.max_abs_phi_last_2s, 0.05);
  EXPECT_EQ(o.controller_exit, 0);
  std::ifstream in(std::filesystem::temp_directory_path() / "derivlab-closed-loop-backup" / "controller.log");
  const std::string log((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(log.find("switching to the backup"), std::string::npos) << log;
}

TEST(ClosedLoopServices, LostPrimaryWithoutBackupStopsSafely) {
  const Outcome o = RunLab(PendulumFaults{}, 73, "safestop", false, 3.0);
  EXPECT_FALSE(o.rail_hit);
  EXPECT_EQ(o.controller_exit, 1);  // did not finish the stabilisation
  std::ifstream in(std::filesystem::temp_directory_path() / "derivlab-closed-loop-safestop" / "controller.log");
  const std::string log((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(log.find("safe stop"), std::string::npos) << log;
}

}  // namespace
}  // namespace derivlab::pendulum

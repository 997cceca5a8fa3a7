// Multi-process test of derivlab-diagnosis (DDS domains 61-64, 97-98): this test process plays the
// plant and the estimators (the pendulum library and StreamingEstimators), publishing
// measurements and estimates on DDS; the real derivlab-diagnosis process must publish the
// right FaultReport.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <gtest/gtest.h>

#include "derivlab/dds/qos.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/msg/topics.h"
#include "derivlab/pendulum/model.h"
#include "derivlab/pendulum/trajectory.h"
#include "derivlab/process/child.h"

namespace derivlab::pendulum {
namespace {

const char* kConfig = R"(name: "diagnosis"
source: "plant"
x_variant: "diag-x"
phi_variant: "diag-phi"
time_offset_s: -2.0
exit_after_report: true
duration_s: 120
)";

std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("derivlab-diagnosis-" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// derivlab-diagnosis on `domain` with `config`, output to `log` (stopped by its pid only).
process::ChildProcess Diagnosis(const std::filesystem::path& config, int domain, const std::string& log) {
  process::ProcessSpec spec;
  spec.name = "diagnosis";
  spec.executable = std::string(DERIVLAB_BIN_DIR) + "/derivlab-diagnosis";
  spec.args = {"--config", config.string()};
  spec.env = {"DERIVLAB_DOMAIN=" + std::to_string(domain)};
  return process::ChildProcess(spec, log);
}

void FillEstimate(derivlab_msg_Estimate& e, const char* variant, const char* channel, int deriv,
                  std::uint64_t seq, std::uint64_t k, double t, const estimator::Estimate& est) {
  e = derivlab_msg_Estimate{};
  msg::SetName(e.variant_id, variant);
  msg::SetName(e.channel, channel);
  msg::SetName(e.estimator, "test-estimator");
  msg::SetName(e.source, "plant");
  e.seq = seq;
  e.source_seq = k;
  e.sample_t_s = t;
  e.eval_t_s = t;
  e.deriv = static_cast<std::uint8_t>(deriv);
  e.order = 2;
  e.window_s = 0.16;
  e.eval_offset_s = 0.16;
  for (int i = 0; i <= 2; ++i) e.d[i] = est.d[i];
  e.value = est.d[deriv];
  e.status = est.ready() ? derivlab_msg_ESTIMATE_READY : derivlab_msg_ESTIMATE_NOT_READY;
}

/// Publishes the open-loop side-step of a plant with `faults` in domain `domain` and returns
/// the FaultReport the diagnosis process published (nullopt if none within the timeout).
std::optional<derivlab_msg_FaultReport> RunDistributed(const PendulumFaults& faults, int domain,
                                                       const std::string& name, int* exit_code) {
  const auto dir = TempDir(name);
  const auto cfg = dir / "diagnosis.textproto";
  std::ofstream(cfg) << kConfig;
  process::ChildProcess child = Diagnosis(cfg, domain,
              (dir / "diagnosis.log").string());

  dds::Participant p(domain);
  dds::Writer<derivlab_msg_Measurement> meas(p, dds::SensorStreamQos(1e-3, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_Estimate> est(p, dds::EstimateQos(1e-3, dds::Delivery::kLossless));
  dds::Reader<derivlab_msg_FaultReport> reports(p, dds::ControlQos());
  EXPECT_TRUE(meas.WaitForReaders(1, 60.0)) << "diagnosis did not subscribe";
  EXPECT_TRUE(est.WaitForReaders(1, 60.0));

  const Trajectory side = DesignTrajectory(PendulumParams{}, SideStepSpec());
  PlantConfig pc;
  pc.faults = faults;
  pc.sensors.seed = 21;
  pc.initial.t_s = -2.0;
  pc.initial.x_m = 0.6;
  PendulumPlant plant(pc);
  estimator::StreamConfig sc{2, 160, 1e-3, estimator::EvalPoint::End()};
  estimator::StreamingEstimator ex(sc), ep(sc);
  std::optional<derivlab_msg_FaultReport> got;
  for (std::uint64_t k = 0; k <= 2000 && !got; ++k) {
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
    EXPECT_TRUE(meas.Write(mm));
    derivlab_msg_Estimate e;
    FillEstimate(e, "diag-x", "x", 1, k + 1, k, t_plant, ex.Update(m.t_s, m.x_m));
    EXPECT_TRUE(est.Write(e));
    FillEstimate(e, "diag-phi", "phi", 2, k + 1, k, t_plant, ep.Update(m.t_s, m.phi_rad));
    EXPECT_TRUE(est.Write(e));
    plant.Step(side.CommandAt(m.t_s, 1e-3));
    if (k % 100 == 0) {
      reports.Take([&](const derivlab_msg_FaultReport& r, const dds::SampleInfo& info) {
        if (info.valid_data) got = r;
      });
    }
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!got && std::chrono::steady_clock::now() < end) {
    reports.Take([&](const derivlab_msg_FaultReport& r, const dds::SampleInfo& info) {
      if (info.valid_data) got = r;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  *exit_code = child.Wait(30.0).exit_code;
  return got;
}

TEST(DiagnosisService, IsolatesAndSizesAnActuatorLossOverDds) {
  PendulumFaults f;
  f.actuator_gain = 0.8;
  int code = -1;
  const auto r = RunDistributed(f, 61, "actuator", &code);
  ASSERT_TRUE(r.has_value()) << "no FaultReport from derivlab-diagnosis";
  EXPECT_EQ(r->kind, derivlab_msg_FAULT_ACTUATOR);
  EXPECT_NEAR(r->estimate, 0.8, 0.02);
  EXPECT_GT(r->r2_var, r->r2_var_predicted);  // Fig. 3: the loss shows in var r2
  EXPECT_NEAR(r->decision_t_s, -0.22, 1e-6);
  EXPECT_EQ(code, 0);
}

TEST(DiagnosisService, HealthyPlantGivesNoFaultAndMatchesThePrediction) {
  int code = -1;
  const auto r = RunDistributed(PendulumFaults{}, 62, "healthy", &code);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->kind, derivlab_msg_FAULT_NONE);
  EXPECT_NEAR(r->r1_var / r->r1_var_predicted, 1.0, 0.2);
  EXPECT_GT(r->r2_var / r->r2_var_predicted, 0.6);
  EXPECT_LT(r->r2_var / r->r2_var_predicted, 1.7);
  EXPECT_EQ(code, 0);
}

TEST(DiagnosisService, AngleOffsetOverDds) {
  PendulumFaults f;
  f.phi_offset_rad = 0.03;
  int code = -1;
  const auto r = RunDistributed(f, 63, "phi", &code);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->kind, derivlab_msg_FAULT_PHI_OFFSET);
  EXPECT_NEAR(r->estimate, 0.03, 0.003);
}

TEST(DiagnosisService, BadConfigNamesFileFieldAndValue) {
  const auto dir = TempDir("badcfg");
  const auto cfg = dir / "bad.textproto";
  std::ofstream(cfg) << "x_variant: \"a\"\nphi_variant: \"b\"\nvar_multiple: 0.5\n";
  process::ChildProcess child = Diagnosis(cfg, 64,
              (dir / "log").string());
  EXPECT_EQ(child.Wait(30.0).exit_code, 2);
  std::ifstream in(dir / "log");
  const std::string log((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(log.find("bad.textproto"), std::string::npos) << log;
  EXPECT_NE(log.find("var_multiple"), std::string::npos) << log;
  EXPECT_NE(log.find("0.5"), std::string::npos) << log;
}

/// The first `steps` steps of a plant at rest, with both diagnosis estimates, on `domain`;
/// then, with `end_kind`, that plant's end event. Returns how derivlab-diagnosis ended
/// (its exit code, -100 if it had to be stopped) and its EVENT_ENDED text.
std::pair<int, std::string> RunUntilThePlantStops(int domain, const std::string& name, const std::string& config,
                                                  std::uint64_t steps,
                                                  std::optional<derivlab_msg_LabEventKind> end_kind) {
  const auto dir = TempDir(name);
  std::ofstream(dir / "diagnosis.textproto") << config;
  process::ChildProcess child = Diagnosis(dir / "diagnosis.textproto", domain, (dir / "diagnosis.log").string());
  dds::Participant p(domain);
  dds::Writer<derivlab_msg_Measurement> meas(p, dds::SensorStreamQos(1e-3, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_Estimate> est(p, dds::EstimateQos(1e-3, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_LabEvent> plant_events(p, dds::EventQos());
  dds::Reader<derivlab_msg_LabEvent> events(p, dds::EventQos());
  EXPECT_TRUE(meas.WaitForReaders(1, 60.0)) << "diagnosis did not subscribe";
  EXPECT_TRUE(est.WaitForReaders(1, 60.0));
  for (std::uint64_t k = 0; k < steps; ++k) {
    derivlab_msg_Measurement mm{};
    msg::SetName(mm.source, "plant");
    mm.seq = k;
    mm.t_s = static_cast<double>(k) * 1e-3;
    mm.ts_s = 1e-3;
    mm.count = 2;
    msg::SetName(mm.channels[0].name, "x");
    mm.channels[0].value = 0.6;
    msg::SetName(mm.channels[1].name, "phi");
    mm.channels[1].value = 0.0;
    EXPECT_TRUE(meas.Write(mm));
    estimator::Estimate at_rest;
    derivlab_msg_Estimate e;
    FillEstimate(e, "diag-x", "x", 1, k + 1, k, mm.t_s, at_rest);
    EXPECT_TRUE(est.Write(e));
    FillEstimate(e, "diag-phi", "phi", 2, k + 1, k, mm.t_s, at_rest);
    EXPECT_TRUE(est.Write(e));
  }
  if (end_kind) {
    derivlab_msg_LabEvent e{};
    msg::SetName(e.source, "plant");
    e.seq = 1;
    e.kind = *end_kind;
    msg::SetName(e.text, "cart hit the rail at t = 0.1 s: experiment stopped");
    EXPECT_TRUE(plant_events.Write(e));
  }
  int code = -100;
  if (child.WaitFor(30.0)) {
    code = child.result()->exit_code;
  } else {
    child.Stop(5.0);
  }
  std::string text;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (text.empty() && std::chrono::steady_clock::now() < end) {
    events.Take([&](const derivlab_msg_LabEvent& e, const dds::SampleInfo& info) {
      if (info.valid_data && e.kind == derivlab_msg_EVENT_ENDED && msg::GetName(e.source) == "diagnosis") {
        text = std::string(msg::GetName(e.text)) + " (code " + std::to_string(e.code) + ")";
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return {code, text};
}

TEST(DiagnosisService, EndsWhenThePlantEndsBeforeTheReport) {
  // The cart hit the rail before the decision time: no report will be possible, and the
  // diagnosis must end with kPeerEnded (4) rather than wait for measurements for ever.
  const auto [code, text] = RunUntilThePlantStops(97, "plant-ended", kConfig, 50, derivlab_msg_EVENT_RAIL_HIT);
  EXPECT_EQ(code, 4) << text;
  EXPECT_NE(text.find("ended (peer ended): the plant plant ended the experiment (rail hit): cart hit the rail"), std::string::npos) << text;
  EXPECT_NE(text.find("(code 4)"), std::string::npos) << text;
}

TEST(DiagnosisService, EndsWhenItsInputsStopForInputTimeout) {
  // The plant (or an estimator) went silent before the report: kPeerSilent (6) after
  // input_timeout_s without a new complete step.
  const auto [code, text] =
      RunUntilThePlantStops(98, "inputs-stopped", std::string(kConfig) + "input_timeout_s: 1\n", 50, std::nullopt);
  EXPECT_EQ(code, 6) << text;
  EXPECT_NE(text.find("ended (peer silent): no complete step"), std::string::npos) << text;
  EXPECT_NE(text.find("input_timeout_s = 1 s"), std::string::npos) << text;
}

}  // namespace
}  // namespace derivlab::pendulum

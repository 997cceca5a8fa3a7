// Multi-process test of derivlab-controller (DDS domains 64-65 and 94-96, one per test): this test
// process plays a free-running (REALTIME) plant, or the real derivlab-plant runs, and the test
// plays the estimators; the real derivlab-controller must answer, and end when the plant does.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <signal.h>

#include "derivlab/dds/qos.h"
#include "derivlab/process/child.h"
#include "derivlab/msg/topics.h"

namespace derivlab::pendulum {
namespace {


derivlab_msg_Estimate Velocity(const char* variant, std::uint64_t k) {
  derivlab_msg_Estimate e{};
  msg::SetName(e.variant_id, variant);
  msg::SetName(e.channel, variant[4] == 'x' ? "x" : "phi");
  msg::SetName(e.source, "plant");
  e.seq = k;
  e.source_seq = k;
  e.sample_t_s = e.eval_t_s = static_cast<double>(k) * 1e-3;
  e.deriv = 1;
  e.order = 2;
  e.window_s = 0.05;
  e.d[1] = 0.0;  // hanging at rest
  e.value = 0.0;
  e.status = derivlab_msg_ESTIMATE_READY;
  return e;
}

derivlab_msg_Measurement AtRest(std::uint64_t k) {
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "plant");
  m.seq = k;
  m.t_s = static_cast<double>(k) * 1e-3;
  m.ts_s = 1e-3;
  m.count = 2;
  msg::SetName(m.channels[0].name, "x");
  m.channels[0].value = 0.6;
  msg::SetName(m.channels[1].name, "phi");
  m.channels[1].value = M_PI;
  return m;
}

// A real controller process on `domain` with `config`; the test plays the free-running plant
// and the estimators on the same domain.
struct ControllerUnderTest {
  ControllerUnderTest(int domain, const std::string& name, const std::string& config)
      : dir(std::filesystem::temp_directory_path() / name), p(domain) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "controller.textproto") << config;
    process::ProcessSpec spec;
    spec.name = "controller";
    spec.executable = std::string(DERIVLAB_BIN_DIR) + "/derivlab-controller";
    spec.args = {"--config", (dir / "controller.textproto").string()};
    spec.env = {"DERIVLAB_DOMAIN=" + std::to_string(domain)};
    child.emplace(spec, dir / "controller.log");
  }
  // Its readers matched our writers and its command writer our reader.
  ::testing::AssertionResult Connected() {
    if (!meas.WaitForReaders(1, 60.0)) return ::testing::AssertionFailure() << "controller did not subscribe";
    if (!est.WaitForReaders(1, 60.0)) return ::testing::AssertionFailure() << "no estimate reader";
    if (!commands.WaitForWriters(1, 60.0)) return ::testing::AssertionFailure() << "no command writer";
    return ::testing::AssertionSuccess();
  }
  // Step k of a cart at rest: its measurement, and the velocity estimates when `estimates`.
  ::testing::AssertionResult Publish(std::uint64_t k, bool estimates) {
    for (const char* v : {"vel-x", "vel-phi"}) {
      if (estimates && !est.Write(Velocity(v, k))) return ::testing::AssertionFailure() << "estimate write timed out";
    }
    if (!meas.Write(AtRest(k))) return ::testing::AssertionFailure() << "measurement write timed out";
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return ::testing::AssertionSuccess();
  }
  // The steps of the commands it sent, in order, once `count` arrived (or 30 s passed).
  std::vector<std::uint64_t> CommandSteps(std::size_t count) {
    std::vector<std::uint64_t> steps;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (steps.size() < count && std::chrono::steady_clock::now() < end) {
      commands.Take([&](const derivlab_msg_ControlCommand& c, const dds::SampleInfo& info) {
        if (info.valid_data) steps.push_back(c.step);
      });
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return steps;
  }
  std::string StopAndLog() {
    child->Stop(10.0);
    return Log();
  }
  std::string Log() const {
    std::ifstream in(dir / "controller.log");
    return {std::istreambuf_iterator<char>(in), {}};
  }
  // Its exit code once it ended by itself within `timeout_s`; -100 when it had to be stopped.
  int EndedWith(double timeout_s) {
    if (!child->WaitFor(timeout_s)) {
      child->Stop(5.0);
      return -100;
    }
    return child->result()->exit_code;
  }
  // Its EVENT_ENDED as heard (within 10 s), if any.
  std::optional<derivlab_msg_LabEvent> Ended() {
    std::optional<derivlab_msg_LabEvent> got;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!got && std::chrono::steady_clock::now() < end) {
      events.Take([&](const derivlab_msg_LabEvent& e, const dds::SampleInfo& info) {
        if (info.valid_data && msg::GetName(e.source) == "controller" && e.kind == derivlab_msg_EVENT_ENDED) got = e;
      });
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return got;
  }
  std::filesystem::path dir;
  std::optional<process::ChildProcess> child;
  dds::Participant p;
  dds::Writer<derivlab_msg_Measurement> meas{p, dds::SensorStreamQos(1e-3, dds::Delivery::kLatest)};
  dds::Writer<derivlab_msg_Estimate> est{p, dds::EstimateQos(1e-3, dds::Delivery::kLatest)};
  dds::Reader<derivlab_msg_ControlCommand> commands{p, dds::CommandQos(10.0)};
  dds::Reader<derivlab_msg_LabEvent> events{p, dds::EventQos()};
};

// A LabEvent of the plant ("plant").
derivlab_msg_LabEvent PlantEvent(derivlab_msg_LabEventKind kind, const char* text) {
  derivlab_msg_LabEvent e{};
  msg::SetName(e.source, "plant");
  e.seq = 1;
  e.kind = kind;
  e.t_s = 0.2;
  e.value = 0.8;
  msg::SetName(e.text, text);
  return e;
}

constexpr const char* kConfig =
    "name: \"controller\"\nsource: \"plant\"\nx_variant: \"vel-x\"\nphi_variant: \"vel-phi\"\n"
    "time_offset_s: -2.0\nstabilise_s: 5\nestimate_timeout_s: 5\nreport_wait_s: 0\n"
    "wait_for_estimate_writers: 1\nstart_timeout_s: 60\n";

TEST(ControllerService, AFreeRunningPlantThatStartedEarlierIsJoinedNotWaitedOnForever) {
  // The first measurements a controller sees may be later than step 0 (published before its
  // reader matched, or lost on the way): it must go on from the first one it has, count the
  // gap and say so, not wait for step 0 for ever while the plant holds the cart.
  ControllerUnderTest controller(65, "derivlab-controller-late-join", kConfig);
  ASSERT_TRUE(controller.Connected());
  constexpr std::uint64_t kFirst = 5, kLast = 30;  // steps 0..4 "published before it listened"
  for (std::uint64_t k = kFirst; k <= kLast; ++k) ASSERT_TRUE(controller.Publish(k, true));
  const auto steps = controller.CommandSteps(kLast - kFirst + 1);
  ASSERT_EQ(steps.size(), kLast - kFirst + 1) << "commands answered: " << steps.size();
  for (std::size_t i = 0; i < steps.size(); ++i) EXPECT_EQ(steps[i], kFirst + i);
  const std::string log = controller.StopAndLog();
  EXPECT_NE(log.find("no measurement of step(s) 0..4"), std::string::npos) << log;
  EXPECT_NE(log.find("going on at step 5"), std::string::npos) << log;
}

TEST(ControllerService, EstimatesOfTheFirstStepsThatNeverCameAreSkippedNotASafeStop) {
  // Discovery is not symmetric: the controller's reader may see the estimators' writers before
  // those writers have matched it, so the estimates of the first steps of a free-running plant
  // never reach it (seen in the compose lab). With nothing to bridge them with, it must start at
  // the first complete step, not time out on step 0, switch to the backup and stop safely.
  ControllerUnderTest controller(64, "derivlab-controller-late-estimates", kConfig);
  ASSERT_TRUE(controller.Connected());
  constexpr std::uint64_t kFirstEstimate = 5, kLast = 30;  // measurements from step 0
  for (std::uint64_t k = 0; k <= kLast; ++k) ASSERT_TRUE(controller.Publish(k, k >= kFirstEstimate));
  const auto steps = controller.CommandSteps(kLast - kFirstEstimate + 1);
  ASSERT_EQ(steps.size(), kLast - kFirstEstimate + 1) << "commands answered: " << steps.size();
  for (std::size_t i = 0; i < steps.size(); ++i) EXPECT_EQ(steps[i], kFirstEstimate + i);
  const std::string log = controller.StopAndLog();
  EXPECT_NE(log.find("no estimates of step(s) 0..4"), std::string::npos) << log;
  EXPECT_NE(log.find("going on at step 5"), std::string::npos) << log;
  EXPECT_EQ(log.find("no backup left, safe stop"), std::string::npos) << log;
  EXPECT_NE(log.find("finished in phase side-step"), std::string::npos) << log;
}

TEST(ControllerService, EndsWhenThePlantReportsARailHitAndPublishesWhy) {
  // The plant's cart hit the rail: the experiment is over. The controller must end by itself
  // with EndReason::kPeerEnded (exit 4) and say so in its EVENT_ENDED, not wait for
  // measurements that will not come (logging missed deadlines for minutes).
  ControllerUnderTest controller(94, "derivlab-controller-rail-hit", kConfig);
  ASSERT_TRUE(controller.Connected());
  for (std::uint64_t k = 0; k <= 10; ++k) ASSERT_TRUE(controller.Publish(k, true));
  ASSERT_EQ(controller.CommandSteps(11).size(), 11u) << controller.Log();
  dds::Writer<derivlab_msg_LabEvent> plant_events(controller.p, dds::EventQos());
  ASSERT_TRUE(plant_events.Write(PlantEvent(derivlab_msg_EVENT_RAIL_HIT, "cart hit the rail at t = 0.2 s")));
  EXPECT_EQ(controller.EndedWith(30.0), 4) << controller.Log();
  const auto ended = controller.Ended();
  ASSERT_TRUE(ended.has_value()) << controller.Log();
  EXPECT_EQ(ended->code, 4);
  const std::string text(msg::GetName(ended->text));
  EXPECT_NE(text.find("ended (peer ended): the plant plant ended the experiment (rail hit)"), std::string::npos)
      << text;
}

TEST(ControllerService, EndsSoonWhenThePlantIsKilled) {
  // A plant killed with SIGKILL publishes nothing more: the controller notices its measurement
  // writer's lost liveliness (1 s lease, SensorStreamQos, plus PeerWatch's 1 s grace) and ends
  // with kPeerLost (exit 5), long before the participant lease (10 s) would unmatch it.
  const auto dir = std::filesystem::temp_directory_path() / "derivlab-controller-plant-killed";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "plant.textproto") << "name: \"plant\"\nts_s: 0.001\npacing: REALTIME\n"
                                            "wait_for_subscribers: 2\nstart_timeout_s: 60\npendulum { }\n";
  std::ofstream(dir / "controller.textproto") << kConfig;
  const auto start = [&](const std::string& name, const std::string& exe) {
    process::ProcessSpec spec;
    spec.name = name;
    spec.executable = std::string(DERIVLAB_BIN_DIR) + "/" + exe;
    spec.args = {"--config", (dir / (name + ".textproto")).string()};
    spec.env = {"DERIVLAB_DOMAIN=95"};
    return std::make_unique<process::ChildProcess>(spec, dir / (name + ".log"));
  };
  // The test plays the estimators (a writer is all the controller waits for) and watches the
  // plant's measurements; it has no measurement writer, which would be a live plant.
  dds::Participant p(95);
  dds::Writer<derivlab_msg_Estimate> est(p, dds::EstimateQos(1e-3, dds::Delivery::kLatest));
  dds::Reader<derivlab_msg_Measurement> meas(p, dds::SensorStreamQos(1e-3, dds::Delivery::kLossless));
  auto controller = start("controller", "derivlab-controller");
  auto plant = start("plant", "derivlab-plant");
  std::uint64_t seen = 0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (seen < 300 && std::chrono::steady_clock::now() < give_up) {
    meas.Take([&](const derivlab_msg_Measurement&, const dds::SampleInfo& info) { seen += info.valid_data; });
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GE(seen, 300u) << "the plant did not run";
  plant->Signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  const bool ended = controller->WaitFor(30.0);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  std::ifstream in(dir / "controller.log");
  const std::string log{std::istreambuf_iterator<char>(in), {}};
  ASSERT_TRUE(ended) << log;
  EXPECT_EQ(controller->result()->exit_code, 5) << log;
  EXPECT_LT(took_s, 8.0) << "before the participant lease (10 s)\n" << log;
  EXPECT_NE(log.find("the plant's measurement writer lost its liveliness"), std::string::npos) << log;
  // Cut short by the lost plant: its last phase is "stopped in", not "finished in".
  EXPECT_NE(log.find("stopped in phase"), std::string::npos) << log;
  EXPECT_EQ(log.find("finished in phase"), std::string::npos) << log;
}

TEST(ControllerService, EndsWhenThePlantIsSilentForPlantTimeout) {
  // A plant that is alive but sends nothing more (stuck): after plant_timeout_s without a
  // measurement, while every measurement was answered, the controller ends with kPeerSilent.
  ControllerUnderTest controller(96, "derivlab-controller-plant-silent", std::string(kConfig) + "plant_timeout_s: 1\n");
  ASSERT_TRUE(controller.Connected());
  for (std::uint64_t k = 0; k <= 10; ++k) ASSERT_TRUE(controller.Publish(k, true));
  ASSERT_EQ(controller.CommandSteps(11).size(), 11u) << controller.Log();
  const auto silent_from = std::chrono::steady_clock::now();
  EXPECT_EQ(controller.EndedWith(30.0), 6) << controller.Log();
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - silent_from).count(), 1.0);
  const auto ended = controller.Ended();
  ASSERT_TRUE(ended.has_value()) << controller.Log();
  EXPECT_EQ(ended->code, 6);
  EXPECT_NE(std::string(msg::GetName(ended->text)).find("no measurement of step 11 from plant"), std::string::npos)
      << msg::GetName(ended->text);
}

TEST(ControllerService, ABadPlantTimeoutIsRejectedNamingFileFieldAndValue) {
  const auto dir = std::filesystem::temp_directory_path() / "derivlab-controller-bad-timeout";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "controller.textproto") << kConfig << "plant_timeout_s: -1\n";
  process::ProcessSpec spec;
  spec.name = "controller";
  spec.executable = std::string(DERIVLAB_BIN_DIR) + "/derivlab-controller";
  spec.args = {"--config", (dir / "controller.textproto").string()};
  process::ChildProcess child(spec, dir / "controller.log");
  ASSERT_TRUE(child.WaitFor(30.0));
  EXPECT_EQ(child.result()->exit_code, 2);
  std::ifstream in(dir / "controller.log");
  const std::string log{std::istreambuf_iterator<char>(in), {}};
  EXPECT_NE(log.find("plant_timeout_s"), std::string::npos) << log;
  EXPECT_NE(log.find("-1"), std::string::npos) << log;
}

}  // namespace
}  // namespace derivlab::pendulum

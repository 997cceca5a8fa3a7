// Multi-process test of derivlab-controller (DDS domains 64-65, one per test): this test process plays a
// free-running (REALTIME) plant and the estimators; the real derivlab-controller must answer.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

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
    std::ifstream in(dir / "controller.log");
    return {std::istreambuf_iterator<char>(in), {}};
  }
  std::filesystem::path dir;
  std::optional<process::ChildProcess> child;
  dds::Participant p;
  dds::Writer<derivlab_msg_Measurement> meas{p, dds::SensorStreamQos(1e-3, dds::Delivery::kLatest)};
  dds::Writer<derivlab_msg_Estimate> est{p, dds::EstimateQos(1e-3, dds::Delivery::kLatest)};
  dds::Reader<derivlab_msg_ControlCommand> commands{p, dds::CommandQos(10.0)};
};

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

}  // namespace
}  // namespace derivlab::pendulum

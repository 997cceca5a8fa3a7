// derivlab-plant as a real process in closed loop with a test-side controller over loopback DDS
// (domains 86-89 and 92-93, one per TEST so that ctest may run them in parallel).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"
#include "derivlab/process/child.h"

namespace derivlab::plant {
namespace {

namespace fs = std::filesystem;
constexpr double kTs = 0.001;

fs::path Scratch(const std::string& test) {
  const fs::path d = fs::path(DERIVLAB_BIN_DIR) / ".." / "test-out" / "plant" / test;
  fs::create_directories(d);
  return d;
}

fs::path Write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string ReadAll(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// A lockstep pendulum plant obeying controller "ctl", with `extra` appended (text format).
std::string PlantConfig(const std::string& extra, const std::string& pendulum = "") {
  return "name: \"plant\"\nts_s: 0.001\npacing: LOCKSTEP\ncontroller: \"ctl\"\n"
         "wait_for_subscribers: 1\nwait_for_truth_subscribers: 1\nstart_timeout_s: 30\n"
         "health_period_s: 0.5\n" + extra + "\npendulum { " + pendulum + " }\n";
}

/// derivlab-plant started by this test, on `domain`; stopped only by its own pid.
class PlantProcess {
 public:
  PlantProcess(const fs::path& config, int domain, fs::path log) : log_(std::move(log)) {
    const std::string exe = std::string(DERIVLAB_BIN_DIR) + "/derivlab-plant";
    pid_ = fork();
    if (pid_ == 0) {
      setenv("DERIVLAB_DOMAIN", std::to_string(domain).c_str(), 1);
      if (!freopen(log_.c_str(), "w", stdout)) _exit(126);
      dup2(fileno(stdout), fileno(stderr));
      execl(exe.c_str(), exe.c_str(), "--config", config.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~PlantProcess() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  /// The exit code, -1 for a signal, -2 when it still runs after `timeout_s`.
  int Wait(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -2;
  }
  std::string Log() const { return ReadAll(log_); }

 private:
  pid_t pid_ = -1;
  fs::path log_;
};

struct Meas {
  std::uint64_t seq;
  double t_s, x_m, phi_rad;
};
struct Truth {
  std::uint64_t seq;
  double t_s, x_m, v_m_s, phi_rad;
};

/// The test's side of the loop: reads measurements and truth of plant "plant", writes commands.
class TestController {
 public:
  explicit TestController(int domain)
      : participant_(domain),
        meas_reader_(participant_, dds::SensorStreamQos(kTs, dds::Delivery::kLossless)),
        truth_reader_(participant_, dds::SensorStreamQos(kTs, dds::Delivery::kLossless)),
        writer_(participant_, dds::CommandQos(10.0)),
        health_reader_(participant_, dds::HealthQos(0.0)),
        ws_(participant_) {
    ws_.Attach(meas_reader_.condition(), [this] { Poll(); });
    ws_.Attach(truth_reader_.condition(), [this] { Poll(); });
  }

  void Poll() {
    meas_reader_.Take([&](const derivlab_msg_Measurement& m, const dds::SampleInfo& info) {
      if (!info.valid_data || msg::GetName(m.source) != "plant") return;
      ASSERT_EQ(m.count, 2);
      ASSERT_EQ(msg::GetName(m.channels[0].name), "x");
      ASSERT_EQ(msg::GetName(m.channels[1].name), "phi");
      meas.push_back({m.seq, m.t_s, m.channels[0].value, m.channels[1].value});
    });
    truth_reader_.Take([&](const derivlab_msg_GroundTruth& g, const dds::SampleInfo& info) {
      if (!info.valid_data || msg::GetName(g.source) != "plant") return;
      truth.push_back({g.seq, g.t_s, g.channels[0].d[0], g.channels[0].d[1], g.channels[1].d[0]});
    });
    health_reader_.Take([&](const derivlab_msg_ServiceHealth& h, const dds::SampleInfo& info) {
      if (info.valid_data && msg::GetName(h.service) == "plant") health = h;
    });
  }
  /// Waits until at least `n` measurements arrived (or `timeout_s`); true when they did.
  bool WaitMeasurements(std::size_t n, double timeout_s) { return WaitCount(meas, n, timeout_s); }
  /// The same for ground truth (a separate topic: it may arrive after the measurement).
  bool WaitTruth(std::size_t n, double timeout_s) { return WaitCount(truth, n, timeout_s); }
  template <class V>
  bool WaitCount(const V& v, std::size_t n, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    Poll();
    while (v.size() < n) {
      const double left = std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0) return false;
      ws_.WaitOnce(std::min(left, 0.1));
    }
    return true;
  }
  /// Collects for `seconds` of wall time.
  void Idle(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) ws_.WaitOnce(0.02);
    Poll();
  }
  void Send(std::uint64_t step, double u, double u_dot, derivlab_msg_ControlMode mode = derivlab_msg_MODE_STABILIZE,
            const std::string& source = "ctl") {
    Write(Command(step, u, u_dot, mode, source));
  }
  /// The command Send writes, to break one field of it first.
  derivlab_msg_ControlCommand Command(std::uint64_t step, double u, double u_dot,
                                      derivlab_msg_ControlMode mode = derivlab_msg_MODE_STABILIZE,
                                      const std::string& source = "ctl") {
    derivlab_msg_ControlCommand c{};
    msg::SetName(c.source, source);
    msg::SetName(c.plant, "plant");
    c.seq = ++seq_;
    c.step = step;
    c.t_s = static_cast<double>(step) * kTs;
    c.u = u;
    c.u_dot = u_dot;
    c.mode = mode;
    c.pub_time_ns = dds::WallTimeNs();
    return c;
  }
  void Write(const derivlab_msg_ControlCommand& c) {
    // Discovery is not symmetric: the plant's reader may have matched this writer (so the plant
    // started) before this writer learnt of that reader, and a volatile command written then
    // would never reach it. A controller must wait for its writer to match before the first send.
    ASSERT_TRUE(writer_.WaitForReaders(1, 30)) << "no command reader matched";
    ASSERT_TRUE(writer_.Write(c));
  }
  /// Lockstep: answers measurement k with input(k) for k = from .. to-1 (waiting up to
  /// `timeout_s` for each); returns the number of commands sent.
  std::uint64_t Drive(std::uint64_t from, std::uint64_t to,
                      const std::function<std::pair<double, double>(std::uint64_t)>& input,
                      double timeout_s = 30.0) {
    std::uint64_t k = from;
    for (; k < to; ++k) {
      if (!WaitMeasurements(k + 1, timeout_s)) break;
      const auto [u, u_dot] = input(k);
      Send(k, u, u_dot);
    }
    return k - from;
  }
  bool WaitForPlant(double timeout_s) { return meas_reader_.WaitForWriters(1, timeout_s); }

  std::vector<Meas> meas;
  std::vector<Truth> truth;
  std::optional<derivlab_msg_ServiceHealth> health;  ///< the plant's newest health sample

 private:
  dds::Participant participant_;
  dds::Reader<derivlab_msg_Measurement> meas_reader_;
  dds::Reader<derivlab_msg_GroundTruth> truth_reader_;
  dds::Writer<derivlab_msg_ControlCommand> writer_;
  dds::Reader<derivlab_msg_ServiceHealth> health_reader_;
  dds::WaitSet ws_;
  std::uint64_t seq_ = 0;
};

void ExpectContiguous(const std::vector<Meas>& m) {
  for (std::size_t i = 0; i < m.size(); ++i) {
    ASSERT_EQ(m[i].seq, i);
    ASSERT_DOUBLE_EQ(m[i].t_s, static_cast<double>(i) * kTs);  // t = k Ts from 0
  }
}

TEST(PlantLockstep, AdvancesExactlyOneStepPerCommandAndStopsOnModeStop) {
  const fs::path dir = Scratch("lockstep_advance");
  TestController ctl(86);
  PlantProcess plant(Write(dir, "plant.textproto", PlantConfig("command_timeout_s: 30\nnoise { seed: 3 }")), 86,
                     dir / "plant.log");
  ASSERT_TRUE(ctl.WaitMeasurements(1, 30)) << plant.Log();
  // Without a command the plant does not advance.
  ctl.Idle(0.5);
  ASSERT_EQ(ctl.meas.size(), 1u) << plant.Log();
  ASSERT_EQ(ctl.truth.size(), 1u);
  EXPECT_DOUBLE_EQ(ctl.truth[0].x_m, 0.6);
  // One command, one step.
  ctl.Send(0, -0.1, 0.0);
  ASSERT_TRUE(ctl.WaitMeasurements(2, 30)) << plant.Log();
  ctl.Idle(0.3);
  ASSERT_EQ(ctl.meas.size(), 2u);
  // A command from another controller, and one for a step already done, do not move it.
  ctl.Send(1, 5.0, 0.0, derivlab_msg_MODE_STABILIZE, "intruder");
  ctl.Send(0, 5.0, 0.0);
  ctl.Idle(0.3);
  ASSERT_EQ(ctl.meas.size(), 2u);
  // 99 more commands, 99 more steps, every one applied over its own interval.
  ASSERT_EQ(ctl.Drive(1, 100, [](std::uint64_t) { return std::pair{-0.1, 0.0}; }), 99u);
  ASSERT_TRUE(ctl.WaitMeasurements(101, 30));
  ctl.Idle(0.3);
  ASSERT_EQ(ctl.meas.size(), 101u);
  ExpectContiguous(ctl.meas);
  ASSERT_EQ(ctl.truth.size(), 101u);
  for (std::uint64_t k = 0; k <= 100; ++k) {
    EXPECT_NEAR(ctl.truth[k].x_m, 0.6 - 0.1 * static_cast<double>(k) * kTs, 1e-12) << k;  // ẋ = u, eq. (38)
  }
  EXPECT_DOUBLE_EQ(ctl.truth[100].v_m_s, -0.1);
  // The measurements are the encoders' readings of that truth (0.1 mm, noise 1e-4 m).
  for (std::uint64_t k = 0; k <= 100; ++k) EXPECT_NEAR(ctl.meas[k].x_m, ctl.truth[k].x_m, 1e-3);
  // A non-finite command is a bad sample: counted, logged, and that step holds the cart still.
  ctl.Send(100, std::nan(""), 0.0);
  ASSERT_TRUE(ctl.WaitMeasurements(102, 30)) << plant.Log();
  ASSERT_TRUE(ctl.WaitTruth(102, 30));
  EXPECT_EQ(ctl.truth[101].x_m, ctl.truth[100].x_m);
  EXPECT_EQ(ctl.truth[101].v_m_s, 0.0);
  // MODE_STOP ends the run with exit 0, nothing more published.
  ctl.Send(101, 0.0, 0.0, derivlab_msg_MODE_STOP);
  EXPECT_EQ(plant.Wait(20), 0) << plant.Log();
  ctl.Idle(0.2);
  EXPECT_EQ(ctl.meas.size(), 102u);
  const std::string log = plant.Log();
  EXPECT_NE(log.find("for step 100 is not finite (u = nan, u_dot = 0): the cart is held still"), std::string::npos)
      << log;
  EXPECT_NE(log.find("MODE_STOP received for step 101"), std::string::npos) << log;
  // The rejected commands are counted in the plant's health (its last sample, at exit).
  ASSERT_TRUE(ctl.health.has_value());
  EXPECT_EQ(ctl.health->rejected_other, 1u);         // the intruder's
  EXPECT_EQ(ctl.health->rejected_out_of_order, 1u);  // step 0 again
  EXPECT_EQ(ctl.health->rejected_non_finite, 1u);    // the NaN
  EXPECT_EQ(ctl.health->samples_in, 103u);  // ctl's commands: steps 0-99, step 0 again, the NaN, the stop
  EXPECT_EQ(ctl.health->samples_out, 102u);
}

struct RampRun {
  std::vector<Meas> meas;
  std::vector<Truth> truth;
};

/// One lockstep run of 500 steps on domain 87 under a smooth velocity ramp u = 0.2 sin(5 t)
/// (with its derivative: the cart moves, the pole swings), ended by MODE_STOP.
RampRun RunRamp(const fs::path& dir, const std::string& name, const std::string& extra, const std::string& pendulum = "") {
  TestController ctl(87);
  PlantProcess plant(Write(dir, name + ".textproto", PlantConfig(extra, pendulum)), 87, dir / (name + ".log"));
  const auto input = [](std::uint64_t k) {
    const double t = static_cast<double>(k) * kTs;
    return std::pair{0.2 * std::sin(5.0 * t), std::cos(5.0 * t)};
  };
  EXPECT_EQ(ctl.Drive(0, 500, input), 500u) << plant.Log();
  EXPECT_TRUE(ctl.WaitMeasurements(501, 30));
  EXPECT_TRUE(ctl.WaitTruth(501, 30));
  ctl.Send(500, 0.0, 0.0, derivlab_msg_MODE_STOP);
  EXPECT_EQ(plant.Wait(20), 0) << plant.Log();
  ctl.Poll();
  ExpectContiguous(ctl.meas);
  EXPECT_EQ(ctl.truth.size(), ctl.meas.size());
  return {ctl.meas, ctl.truth};
}

TEST(PlantLockstep, BadCommandsAreCountedByReasonAndNeverMoveThePlant) {
  const fs::path dir = Scratch("lockstep_bad_commands");
  TestController ctl(85);
  PlantProcess plant(Write(dir, "plant.textproto", PlantConfig("command_timeout_s: 30\nnoise { seed: 3 }")), 85,
                     dir / "plant.log");
  ASSERT_TRUE(ctl.WaitMeasurements(1, 30)) << plant.Log();
  ctl.Send(0, -0.1, 0.0);
  ASSERT_TRUE(ctl.WaitMeasurements(2, 30)) << plant.Log();
  // Commands for step 1, each broken in one field: none may step the plant, nor be kept as
  // the command for step 1. (An enum out of range cannot be sent: Cyclone refuses to write it.)
  auto bad = [&] { return ctl.Command(1, 5.0, 0.0); };
  auto c = bad();
  c.t_s = 1e12;  // bad time
  ctl.Write(c);
  c = bad();
  c.t_s = -1;
  ctl.Write(c);
  c = bad();
  c.source[0] = '\0';  // unknown id
  ctl.Write(c);
  c = bad();
  c.plant[0] = '\0';
  ctl.Write(c);
  ctl.Idle(0.5);
  ASSERT_EQ(ctl.meas.size(), 2u) << "a bad command stepped the plant\n" << plant.Log();
  // The good command for step 1 is then the one used: u = -0.1, not the bad ones' 5.
  ctl.Send(1, -0.1, 0.0);
  ASSERT_TRUE(ctl.WaitMeasurements(3, 30)) << plant.Log();
  ASSERT_TRUE(ctl.WaitTruth(3, 30));
  EXPECT_DOUBLE_EQ(ctl.truth[2].v_m_s, -0.1);
  // Health counts each reason; the plant still runs.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < end &&
         !(ctl.health && ctl.health->rejected_bad_time == 2 && ctl.health->rejected_unknown_id == 2))
    ctl.Idle(0.1);
  ASSERT_TRUE(ctl.health.has_value()) << plant.Log();
  EXPECT_EQ(ctl.health->rejected_bad_time, 2u);
  EXPECT_EQ(ctl.health->rejected_unknown_id, 2u);
  EXPECT_EQ(ctl.health->rejected_non_finite, 0u);
  EXPECT_EQ(plant.Wait(0.1), -2) << "the plant ended\n" << plant.Log();
  ctl.Send(2, 0.0, 0.0, derivlab_msg_MODE_STOP);
  EXPECT_EQ(plant.Wait(20), 0) << plant.Log();
}

TEST(PlantMeasurements, AreBitIdenticalPerSeedAndShowTheEncodersAndOffsets) {
  const fs::path dir = Scratch("measurements");
  const auto a = RunRamp(dir, "seed11-a", "noise { seed: 11 }").meas;
  const auto b = RunRamp(dir, "seed11-b", "noise { seed: 11 }").meas;
  const auto c = RunRamp(dir, "seed12", "noise { seed: 12 }").meas;
  ASSERT_EQ(a.size(), 501u);
  ASSERT_EQ(b.size(), 501u);
  ASSERT_EQ(c.size(), 501u);
  int differ_c = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(std::memcmp(&a[k].x_m, &b[k].x_m, sizeof(double)), 0) << k;
    EXPECT_EQ(std::memcmp(&a[k].phi_rad, &b[k].phi_rad, sizeof(double)), 0) << k;
    differ_c += a[k].phi_rad != c[k].phi_rad;
  }
  // The noise is real: another seed gives other readings (σ = 1e-3 rad is ~0.65 counts).
  EXPECT_GT(differ_c, 100);
  // The input moved the cart: x(0.5 s) = 0.6 + 0.04 (1 - cos 2.5) ≈ 0.672.
  EXPECT_NEAR(a.back().x_m, 0.6 + 0.04 * (1 - std::cos(2.5)), 1e-3);

  // Angle offset, noiseless encoders: φ_m − f_φ is a whole number of 2π/4096 counts, within
  // half a count of the true φ (eq. 40).
  const double q = 2 * M_PI / 4096;
  const RampRun d = RunRamp(dir, "phi-offset", "",
                        "phi_offset_rad: 0.03 sensors { angle_noise_std_rad: 0 cart_noise_std_m: 0 }");
  ASSERT_EQ(d.meas.size(), 501u);
  ASSERT_EQ(d.truth.size(), 501u);
  for (std::size_t k = 0; k < d.meas.size(); ++k) {
    const double counts = (d.meas[k].phi_rad - 0.03) / q;
    EXPECT_NEAR(counts, std::nearbyint(counts), 1e-6) << k;
    EXPECT_LE(std::abs(d.meas[k].phi_rad - 0.03 - d.truth[k].phi_rad), q / 2 + 1e-12) << k;
    EXPECT_LE(std::abs(d.meas[k].x_m - d.truth[k].x_m), 0.5e-4 + 1e-12) << k;
  }
  // Cart offset with the default encoders: the mean of x_m − x is f_x (eq. 39).
  const RampRun e = RunRamp(dir, "x-offset", "noise { seed: 2 }", "x_offset_m: 0.02");
  ASSERT_EQ(e.meas.size(), 501u);
  ASSERT_EQ(e.truth.size(), 501u);
  double sum = 0;
  for (std::size_t k = 0; k < e.meas.size(); ++k) sum += e.meas[k].x_m - e.truth[k].x_m;
  EXPECT_NEAR(sum / static_cast<double>(e.meas.size()), 0.02, 2e-5);  // σ 1e-4 m: 5 standard errors ≈ 2e-5
}

TEST(PlantCommandLoss, LockstepTimesOutNamingTheStepAndRealTimeHoldsTheCart) {
  const fs::path dir = Scratch("command_loss");
  {
    TestController ctl(88);
    PlantProcess plant(Write(dir, "lockstep.textproto", PlantConfig("command_timeout_s: 0.5")), 88,
                       dir / "lockstep.log");
    ASSERT_EQ(ctl.Drive(0, 10, [](std::uint64_t) { return std::pair{0.0, 0.0}; }), 10u) << plant.Log();
    EXPECT_EQ(plant.Wait(20), 6) << "EndReason::kPeerSilent\n" << plant.Log();
    const std::string log = plant.Log();
    EXPECT_NE(log.find("no command for step 10 (t = 0.01 s) from ctl within 0.5 s (command_timeout_s)"),
              std::string::npos) << log;
    ctl.Idle(0.2);
    EXPECT_EQ(ctl.meas.size(), 11u);
  }
  {
    // REALTIME: zero-order hold of the newest command; when commands stop, the cart stops.
    TestController ctl(88);
    const std::string cfg = "name: \"plant\"\nts_s: 0.001\npacing: REALTIME\ncontroller: \"ctl\"\n"
                            "wait_for_subscribers: 1\nwait_for_truth_subscribers: 1\nnoise { seed: 1 }\n"
                            "pendulum { }\n";
    PlantProcess plant(Write(dir, "realtime.textproto", cfg), 88, dir / "realtime.log");
    ASSERT_TRUE(ctl.WaitMeasurements(1, 30)) << plant.Log();
    // Commands u = 0.2 m/s, one per measurement received, until the cart moved 3 cm (0.15 s of
    // commanded motion; a loaded machine may take longer), then silence.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    std::size_t answered = 0;
    while (ctl.truth.empty() || ctl.truth.back().x_m < 0.63) {
      ASSERT_LT(std::chrono::steady_clock::now(), give_up) << "the held command did not move the cart\n"
                                                           << plant.Log();
      ctl.Idle(0.005);
      for (; answered < ctl.meas.size(); ++answered) ctl.Send(ctl.meas[answered].seq, 0.2, 0.0);
    }
    // 700 more steps without a command (0.7 s at 1 kHz).
    ASSERT_TRUE(ctl.WaitTruth(ctl.truth.size() + 700, 20)) << plant.Log();
    // It held still once the commands stopped (50 ms command deadline): the last 300 steps of
    // truth show one position and zero velocity.
    const double x_end = ctl.truth.back().x_m;
    EXPECT_GE(x_end, 0.63);
    std::size_t still = 0;
    for (const auto& t : ctl.truth) {
      if (t.seq + 300 >= ctl.truth.back().seq) {
        EXPECT_EQ(t.x_m, x_end) << t.seq;
        EXPECT_EQ(t.v_m_s, 0.0) << t.seq;
        ++still;
      }
    }
    EXPECT_GT(still, 100u);
    ctl.Send(ctl.meas.back().seq, 0.0, 0.0, derivlab_msg_MODE_STOP);
    EXPECT_EQ(plant.Wait(20), 0) << plant.Log();
    EXPECT_NE(plant.Log().find("holding the cart still (u = 0)"), std::string::npos) << plant.Log();
  }
}

TEST(PlantLockstep, EndsSoonAfterItsControllerIsKilledNotAfterTheParticipantLease) {
  // A controller killed with SIGKILL says nothing: its command writer stays matched until its
  // participant's lease (10 s) expires. Its 1 s automatic liveliness lease (CommandQos) ends
  // sooner; the plant must end then (lease + 1 s grace, about 2 s), with kPeerLost (5). The
  // bound is half the participant lease: generous for a loaded machine, and a plant that only
  // noticed the lost participant would miss it.
  const fs::path dir = Scratch("controller_killed");
  // This process only listens: a command writer of its own would be a live controller.
  dds::Participant participant(92);
  dds::Reader<derivlab_msg_Measurement> meas(participant, dds::SensorStreamQos(kTs, dds::Delivery::kLossless));
  PlantProcess plant(Write(dir, "plant.textproto",
                           "name: \"plant\"\nts_s: 0.001\npacing: LOCKSTEP\ncontroller: \"ctl\"\n"
                           "wait_for_subscribers: 2\nstart_timeout_s: 30\ncommand_timeout_s: 60\npendulum { }\n"),
                     92, dir / "plant.log");
  process::ProcessSpec spec;
  spec.name = "ctl";
  spec.executable = std::string(DERIVLAB_BIN_DIR) + "/derivlab_test_echo_controller";
  spec.env = {"DERIVLAB_DOMAIN=92"};
  process::ChildProcess ctl(spec, dir / "ctl.log");
  // Stepping in lockstep with the stand-in controller: 200 steps answered.
  std::uint64_t seen = 0;
  dds::WaitSet ws(participant);
  ws.Attach(meas.condition(), [&] {
    meas.Take([&](const derivlab_msg_Measurement&, const dds::SampleInfo& info) { seen += info.valid_data; });
  });
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (seen < 200 && std::chrono::steady_clock::now() < give_up) ws.WaitOnce(0.1);
  ASSERT_GE(seen, 200u) << plant.Log();
  ctl.Signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  const int code = plant.Wait(30);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  const std::string log = plant.Log();
  EXPECT_EQ(code, 5) << "EndReason::kPeerLost\n" << log;
  EXPECT_LT(took_s, 5.0) << "half the participant lease\n" << log;
  EXPECT_NE(log.find("the controller's command writer lost its liveliness"), std::string::npos) << log;
}

TEST(PlantLockstep, EndsWhenItsControllerPublishesItsEnd) {
  // A controller that ends without MODE_STOP (a stop, a lost plant stream) says so on
  // derivlab/lab_event: the plant waiting for its next command ends at once with kPeerEnded (4),
  // not after command_timeout_s, although the controller's writer is still alive.
  const fs::path dir = Scratch("controller_ended");
  TestController ctl(93);
  PlantProcess plant(Write(dir, "plant.textproto", PlantConfig("command_timeout_s: 60")), 93, dir / "plant.log");
  ASSERT_EQ(ctl.Drive(0, 10, [](std::uint64_t) { return std::pair{0.0, 0.0}; }), 10u) << plant.Log();
  dds::Participant participant(93);
  dds::Writer<derivlab_msg_LabEvent> events(participant, dds::EventQos());
  derivlab_msg_LabEvent e{};
  msg::SetName(e.source, "ctl");
  e.seq = 1;
  e.kind = derivlab_msg_EVENT_ENDED;
  e.code = 5;
  msg::SetName(e.text, "ended (peer lost): the plant's measurement writer lost its liveliness");
  ASSERT_TRUE(events.WaitForReaders(1, 30.0));
  const auto sent = std::chrono::steady_clock::now();
  ASSERT_TRUE(events.Write(e));
  EXPECT_EQ(plant.Wait(30), 4) << "EndReason::kPeerEnded\n" << plant.Log();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count(), 20.0);
  const std::string log = plant.Log();
  EXPECT_NE(log.find("the controller ended while step 10 waited for its command: ctl ended with code 5"),
            std::string::npos)
      << log;
}

TEST(PlantRail, HittingTheRailStopsTheExperimentWithExitOne) {
  const fs::path dir = Scratch("rail_hit");
  TestController ctl(89);
  PlantProcess plant(Write(dir, "plant.textproto", PlantConfig("")), 89, dir / "plant.log");
  // u = 1 m/s from x = 0.6 m: the cart reaches the end of the 0.8 m rail at t = 0.2 s.
  ctl.Drive(0, 1000, [](std::uint64_t) { return std::pair{1.0, 0.0}; }, 3.0);
  EXPECT_EQ(plant.Wait(20), 1) << plant.Log();
  ctl.Idle(0.2);
  const std::string log = plant.Log();
  EXPECT_NE(log.find("cart hit the rail at t = 0.2"), std::string::npos) << log;
  ASSERT_FALSE(ctl.truth.empty());
  // The last truth is published: the cart at the rail's end, one sample after the last measurement.
  EXPECT_GE(ctl.truth.back().x_m, 0.8 - 1e-9);
  EXPECT_NEAR(ctl.truth.back().t_s, 0.2, 1.5e-3);
  EXPECT_EQ(ctl.truth.back().seq, ctl.meas.back().seq + 1);
  for (const auto& m : ctl.meas) EXPECT_LT(m.x_m, 0.8 + 1e-3);
}

std::pair<int, std::string> RunBadConfig(const std::string& name, const std::string& text) {
  const fs::path dir = Scratch("bad_config");
  const fs::path cfg = Write(dir, name, text);
  PlantProcess p(cfg, 89, dir / (name + ".log"));
  const int code = p.Wait(20);
  return {code, p.Log()};
}

TEST(PlantConfig, BadValuesNameFileFieldAndValueAndExitTwo) {
  struct Case {
    std::string file, text, expect;
  };
  const std::vector<Case> cases = {
      {"lockstep-chen.textproto", "pacing: LOCKSTEP\nchen { }\n",
       "lockstep-chen.textproto: field \"pacing\": value \"LOCKSTEP\" needs a model that takes a control input"},
      {"timeout.textproto", PlantConfig("command_timeout_s: -1"),
       "timeout.textproto: field \"command_timeout_s\": value -1 is not a positive number of seconds"},
      {"sigma.textproto", PlantConfig("noise { sigma: 1 }"),
       "sigma.textproto: field \"noise.sigma\": value 1 does not apply to the pendulum"},
      {"quantum.textproto", PlantConfig("noise { quantum: 0.01 }"),
       "quantum.textproto: field \"noise.quantum\": value 0.01 does not apply to the pendulum"},
      {"counts.textproto", PlantConfig("", "sensors { angle_counts_per_rev: 0 }"),
       "counts.textproto: field \"pendulum.sensors.angle_counts_per_rev\": value 0 is not >= 1"},
      {"cartnoise.textproto", PlantConfig("", "sensors { cart_noise_std_m: -0.5 }"),
       "cartnoise.textproto: field \"pendulum.sensors.cart_noise_std_m\": value -0.5 is not a finite number >= 0"},
      {"twofaults.textproto", PlantConfig("", "x_offset_m: 0.02 phi_offset_rad: 0.01"),
       "twofaults.textproto: pendulum: faults: at most one fault at a time"},
  };
  for (const auto& c : cases) {
    const auto [code, log] = RunBadConfig(c.file, c.text);
    EXPECT_EQ(code, 2) << c.file << ": " << log;
    // "error: <path>/<file>: field ...": the file (with its path), the field and the value.
    EXPECT_NE(log.find("error: "), std::string::npos) << c.file << ": " << log;
    EXPECT_NE(log.find("/" + c.expect), std::string::npos) << c.file << ": " << log;
  }
}

// Not a test (speed is no test here): `derivlab_plant_node_test --gtest_also_run_disabled_tests
// --gtest_filter='*Lockstep7100*'` times a 7100-step lockstep run (the scenario's length) with a
// trivial controller on domain 86.
TEST(PlantBench, DISABLED_Lockstep7100Steps) {
  const fs::path dir = Scratch("bench");
  TestController ctl(86);
  PlantProcess plant(Write(dir, "plant.textproto", PlantConfig("")), 86, dir / "plant.log");
  ASSERT_TRUE(ctl.WaitMeasurements(1, 30));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(ctl.Drive(0, 7100, [](std::uint64_t) { return std::pair{0.0, 0.0}; }), 7100u);
  ASSERT_TRUE(ctl.WaitMeasurements(7101, 30));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ctl.Send(7100, 0.0, 0.0, derivlab_msg_MODE_STOP);
  EXPECT_EQ(plant.Wait(20), 0);
  std::printf("lockstep: 7100 steps in %.2f s = %.0f steps/s (%.0f us per round trip)\n", s, 7100 / s,
              1e6 * s / 7100);
}

}  // namespace
}  // namespace derivlab::plant

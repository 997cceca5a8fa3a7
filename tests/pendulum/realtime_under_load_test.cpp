// `derivlab scenario --realtime --fault actuator:0.8` (the plant free-running at 1 ms per step)
// 20 times in a row while a busy loop keeps one core busy (DDS domain 91): every run must swing
// the pendulum up and stabilise it. A stall of the controller or the estimators then leaves the
// plant without a fresh command; it applies the controller's plan by step stamp instead
// (ControlCommand.plan_u), so the open-loop swing-up stays as designed. Only what holds at any
// speed is asserted: the outcome, and every step up to the controller's last published.

#include <signal.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scenario_run.h"

namespace derivlab::pendulum {
namespace {

using nlohmann::json;

constexpr int kRuns = 20;
constexpr unsigned kBusyBoundS = 1800;  // the busy loop ends by itself after this, whatever happens

/// A child process spinning on one core from construction to destruction (SIGKILL then; it
/// also dies with this process, and after kBusyBoundS at the latest).
class BusyCore {
 public:
  BusyCore() {
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      alarm(kBusyBoundS);
      volatile unsigned long spins = 0;
      for (;;) spins = spins + 1;
    }
  }
  BusyCore(const BusyCore&) = delete;
  BusyCore& operator=(const BusyCore&) = delete;
  ~BusyCore() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  bool running() const { return pid_ > 0 && kill(pid_, 0) == 0; }

 private:
  pid_t pid_ = -1;
};

TEST(RealtimeUnderLoad, TwentySwingUpsInARowWithOneCoreBusy) {
  BusyCore busy;
  ASSERT_TRUE(busy.running()) << "cannot start the busy loop";
  int successes = 0;
  for (int i = 1; i <= kRuns; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const ScenarioRun r =
        RunScenarioBinary("realtime-load", "--realtime --fault actuator:0.8 --json --no-plot --seed 31 --domain 91");
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    json j;
    try {
      j = json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "run " << i << ": not one JSON object on stdout: " << e.what() << "\n"
                    << r.out << "\n--- stderr ---\n"
                    << r.err;
      continue;
    }
    const bool ok = r.code == 0 && j.value("success", false);
    EXPECT_TRUE(ok) << "run " << i << ": exit " << r.code << ", " << j["outcome"]
                    << "; timing: " << j["timing"].dump() << "\n--- stderr ---\n"
                    << r.err;
    EXPECT_EQ(j["services"]["plant"]["exit_code"], 0) << "run " << i << ": " << j["services"];
    // The controller's last step is t = 7.1 s (step 9100); the plant free-runs until its
    // MODE_STOP arrives: every step up to there was published and heard, perhaps a few more.
    EXPECT_GE(j["plant_steps"].get<std::uint64_t>(), 9101u) << "run " << i;
    if (ok) ++successes;
    std::fprintf(stderr, "run %d: %s in %.1f s; plant %s\n", i, ok ? "success" : "FAILED", wall_s,
                 j["timing"]["plant"]["command_age"].dump().c_str());
  }
  EXPECT_TRUE(busy.running()) << "the busy loop ended before the runs did";
  EXPECT_EQ(successes, kRuns);
}

}  // namespace
}  // namespace derivlab::pendulum

// derivlab/dds/waitset.h: the waitset loop wakes on its guard condition and on attached
// conditions, times out, and ticks.
#include "derivlab/dds/waitset.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "test_env.h"

namespace derivlab::dds {
namespace {
using testing::UseDomain;

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(WaitSet, TheStopGuardWakesABlockedWait) {
  UseDomain(179);
  Participant p;
  GuardCondition stop(p);
  WaitSet ws(p);
  ws.AttachStop(stop);
  const auto t0 = std::chrono::steady_clock::now();
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    stop.Trigger();
  });
  const bool go_on = ws.WaitOnce(30.0);
  stopper.join();
  EXPECT_FALSE(go_on);
  EXPECT_LT(Since(t0), 10.0) << "the guard did not wake the wait";
  // Run() returns false (the guard ended it) at once while the guard stays triggered.
  EXPECT_FALSE(ws.Run(30.0));
}

TEST(WaitSet, ATimeoutReturnsWithoutStopping) {
  UseDomain(179);
  Participant p;
  GuardCondition stop(p);
  WaitSet ws(p);
  ws.AttachStop(stop);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(ws.WaitOnce(0.1));
  const double waited = Since(t0);
  EXPECT_GE(waited, 0.09);
  EXPECT_LT(waited, 5.0);
  // A duration ends Run() with true.
  EXPECT_TRUE(ws.Run(0.2));
}

TEST(WaitSet, AnAttachedConditionRunsItsHandlerAndTicksArePeriodic) {
  UseDomain(179);
  Participant p;
  GuardCondition stop(p);
  GuardCondition data(p);  // stands for a reader's read condition
  WaitSet ws(p);
  int handled = 0;
  ws.Attach(data.get(), [&] {
    ++handled;
    data.Reset();
  });
  ws.AttachStop(stop);
  data.Trigger();
  EXPECT_TRUE(ws.WaitOnce(5.0));
  EXPECT_EQ(handled, 1);
  int ticks = 0;
  EXPECT_TRUE(ws.Run(0.55, 0.1, [&] { ++ticks; }));
  EXPECT_GE(ticks, 3);  // five are due; a loaded machine may run a late one once
  EXPECT_LE(ticks, 5);
  // A tick may stop the loop through the guard.
  ticks = 0;
  EXPECT_FALSE(ws.Run(30.0, 0.05, [&] {
    if (++ticks == 3) stop.Trigger();
  }));
  EXPECT_EQ(ticks, 3);
  EXPECT_EQ(handled, 1);  // the data condition was not triggered again
}

}  // namespace
}  // namespace derivlab::dds

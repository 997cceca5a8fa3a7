// derivlab/plant/pacer.h: real-time and free-running pacing of the plant's steps.
#include "derivlab/plant/pacer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <ctime>

namespace derivlab::plant {
namespace {

TEST(Pacer, RealTimeStepsAreNotEarlyAndAStallReanchors) {
  std::atomic<bool> stop{false};
  RealtimePacer p(0.002, 0.05, stop);
  timespec t0{}, t1{};
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (std::uint64_t k = 0; k <= 20; ++k) ASSERT_TRUE(p.WaitForStep(k));
  clock_gettime(CLOCK_MONOTONIC, &t1);
  const double elapsed = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  EXPECT_GE(elapsed, 20 * 0.002 - 1e-4) << "steps ran ahead of real time";
  // (A loaded machine may itself stall a step: count from here.)
  const auto overruns = p.overruns();
  timespec nap{0, 200 * 1000 * 1000};  // a 200 ms stall (> 50 ms resync threshold)
  nanosleep(&nap, nullptr);
  ASSERT_TRUE(p.WaitForStep(21));
  EXPECT_EQ(p.overruns(), overruns + 1);
  // After the re-anchor the schedule is relative to now: the next step waits again.
  clock_gettime(CLOCK_MONOTONIC, &t0);
  ASSERT_TRUE(p.WaitForStep(22));
  clock_gettime(CLOCK_MONOTONIC, &t1);
  EXPECT_GE((t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec), 0.001);
  stop = true;
  EXPECT_FALSE(p.WaitForStep(23));
}

TEST(Pacer, FreeRunStopsWhenAsked) {
  std::atomic<bool> stop{false};
  FreeRunPacer p(stop);
  EXPECT_TRUE(p.WaitForStep(0));
  EXPECT_EQ(p.overruns(), 0u);
  stop = true;
  EXPECT_FALSE(p.WaitForStep(1));
}

}  // namespace
}  // namespace derivlab::plant

// derivlab/monitor/timing_figures.h: a timing quantity's percentiles in its unit, and its line.
#include "derivlab/monitor/timing_figures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace derivlab::monitor {
namespace {

TEST(TimingFigures, PercentilesAreInTheQuantitysUnit) {
  LatencyStats s;
  for (int i = 1; i <= 1000; ++i) s.Add(i * 1e-3);  // 1 .. 1000 steps of 1 ms
  const TimingFigures ms = FiguresOf("command_lateness", "ms", 1e-3, s);
  EXPECT_EQ(ms.count, 1000u);
  EXPECT_NEAR(ms.p50, 500.0, 1e-6);
  EXPECT_NEAR(ms.p90, 900.0, 1e-6);
  EXPECT_NEAR(ms.p99, 990.0, 1e-6);
  EXPECT_NEAR(ms.p999, 999.0, 1e-6);
  EXPECT_NEAR(ms.max, 1000.0, 1e-6);
  const TimingFigures steps = FiguresOf("command_age", "steps", 2e-3, s);
  EXPECT_NEAR(steps.p50, 250.0, 1e-6);
  EXPECT_EQ(steps.Summary().rfind("command_age [steps]: n = 1000, p50 250, p90 450", 0), 0u) << steps.Summary();
}

TEST(TimingFigures, TheSummaryTellsWhatTheStepsAppliedAndNothingMeasuredIsNaN) {
  TimingFigures f = FiguresOf("command_age", "steps", 1e-3, LatencyStats{});
  EXPECT_EQ(f.count, 0u);
  EXPECT_TRUE(std::isnan(f.p50));
  EXPECT_TRUE(std::isnan(f.max));
  EXPECT_EQ(f.Summary().find("steps applied"), std::string::npos);
  f.steps = {9000, 90, 9, 1};
  EXPECT_EQ(f.steps.total(), 9100u);
  EXPECT_NE(f.Summary().find("; steps applied: 9000 own command, 90 planned, 9 held, 1 with u = 0"), std::string::npos)
      << f.Summary();
  EXPECT_THROW(FiguresOf("x", "ms", 0.0, LatencyStats{}), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::monitor

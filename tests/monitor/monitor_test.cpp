// derivlab/monitor/monitor.h: variants are discovered from their estimates and each is aligned
// with the truth of its own channel.
#include "derivlab/monitor/monitor.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "synthetic.h"

namespace derivlab::monitor {
namespace {
using testing::NoisyTone;
using testing::ToneEstimator;
using testing::ToneTruth;

constexpr double kTs = 1e-3;

TEST(Monitor, DiscoversVariantsInArrivalOrderAndKeepsOneTrackerEach) {
  Monitor m(MonitorConfig{});
  const auto y = NoisyTone(100, kTs, 0.0, 1);
  const ToneEstimator est{1, 1, 20, kTs, 0.0};
  EXPECT_TRUE(m.OnEstimate("b", "x", est.At(y, 0)));
  EXPECT_TRUE(m.OnEstimate("a", "x", est.At(y, 0)));
  EXPECT_FALSE(m.OnEstimate("b", "x", est.At(y, 1)));
  ASSERT_EQ(m.trackers().size(), 2u);
  EXPECT_EQ(m.trackers()[0]->id(), "b");
  EXPECT_EQ(m.trackers()[1]->id(), "a");
  ASSERT_NE(m.Find("a"), nullptr);
  EXPECT_EQ(m.Find("a")->channel(), "x");
  EXPECT_EQ(m.Find("c"), nullptr);
  const auto s = m.Summaries();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].id, "b");
  EXPECT_EQ(s[0].received, 2u);
  EXPECT_EQ(s[1].received, 1u);
}

TEST(Monitor, EachVariantIsJudgedAgainstTheTruthOfItsOwnChannel) {
  Monitor m(MonitorConfig{});
  const std::size_t n = 3000;
  const auto y = NoisyTone(n, kTs, 0.0, 2);
  const ToneEstimator est{1, 2, 30, kTs, 0.0};
  for (std::uint64_t k = 0; k < n; ++k) {
    TruthSample tx = ToneTruth(k, kTs);
    TruthSample tz = tx;
    for (double& d : tz.d) d = std::isnan(d) ? d : -d;  // another channel: the opposite signal
    EXPECT_EQ(m.OnTruth("x", tx), TruthStatus::kStored);
    m.OnTruth("z", tz);
    m.OnEstimate("on-x", "x", est.At(y, k));
    m.OnEstimate("on-z", "z", est.At(y, k));  // x's estimate sent as z's: all wrong
  }
  EXPECT_EQ(m.OnTruth("x", ToneTruth(n - 1, kTs)), TruthStatus::kDuplicate);
  ASSERT_NE(m.Truth("x"), nullptr);
  EXPECT_EQ(m.Truth("x")->newest_seq(), n - 1);
  EXPECT_EQ(m.Truth("y"), nullptr);
  const VariantSummary on_x = m.Find("on-x")->Summary(*m.Truth("x"));
  const VariantSummary on_z = m.Find("on-z")->Summary(*m.Truth("z"));
  EXPECT_EQ(on_x.matched, n - 30);
  EXPECT_EQ(on_z.matched, n - 30);
  EXPECT_LT(on_x.rmse, 0.5);   // the quadratic fit's bias only
  EXPECT_GT(on_z.rmse, 5.0);   // about twice the slope's RMS
}

TEST(MonitorConfig, TruthKeepIsSetOrCoversRecordWindowAndSearch) {
  MonitorConfig c;
  c.tracker.record_s = 5.0;
  c.tracker.delay_window_s = 3.0;
  c.tracker.delay_search_max_s = 0.5;
  EXPECT_DOUBLE_EQ(c.EffectiveTruthKeepS(), 5.0 + 3.0 + 0.5 + 2.0);
  c.truth_keep_s = 12.0;
  EXPECT_DOUBLE_EQ(c.EffectiveTruthKeepS(), 12.0);
}

TEST(MonitorConfig, BadValuesAreRefusedNamingTheField) {
  MonitorConfig c;
  c.truth_keep_s = -1.0;
  try {
    Monitor m(c);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("truth_keep_s"), std::string::npos) << e.what();
  }
  c = MonitorConfig{};
  c.tracker.delay_window_s = 0.0;  // the tracker's settings are checked too
  EXPECT_THROW(Monitor m(c), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::monitor

// derivlab/monitor/truth_store.h: the recent ground truth of one channel by sequence number.
#include "derivlab/monitor/truth_store.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "synthetic.h"

namespace derivlab::monitor {
namespace {
using testing::ToneTruth;

constexpr double kTs = 1e-3;

TEST(TruthStore, BridgesSkippedNumbersAndIgnoresStaleSamples) {
  TruthStore s(100.0);
  s.Add(ToneTruth(1, kTs));
  s.Add(ToneTruth(2, kTs));
  s.Add(ToneTruth(5, kTs));
  EXPECT_EQ(s.Add(ToneTruth(5, kTs)), TruthStatus::kDuplicate);
  EXPECT_EQ(s.Add(ToneTruth(4, kTs)), TruthStatus::kOutOfOrder);
  TruthSample bad = ToneTruth(6, kTs);
  bad.d[0] = NAN;
  EXPECT_EQ(s.Add(bad), TruthStatus::kNonFinite);
  EXPECT_EQ(s.counters().missing, 2u);
  EXPECT_NE(s.Get(2), nullptr);
  EXPECT_EQ(s.Get(3), nullptr);
  EXPECT_EQ(s.Get(4), nullptr);
  EXPECT_EQ(s.Get(5)->seq, 5u);
  EXPECT_NEAR(s.Interpolate(1.5, 0), 0.5 * (ToneTruth(1, kTs).d[0] + ToneTruth(2, kTs).d[0]), 1e-12);
  EXPECT_TRUE(std::isnan(s.Interpolate(2.5, 0)));
  EXPECT_DOUBLE_EQ(s.ts_s(), kTs);
}

TEST(TruthStore, ForgetsWhatIsOlderThanItsHorizon) {
  TruthStore s(1.0);
  for (std::uint64_t k = 0; k < 3000; ++k) s.Add(ToneTruth(k, kTs));
  EXPECT_EQ(s.newest_seq(), 2999u);
  EXPECT_LE(s.size(), 1002u);
  EXPECT_EQ(s.Get(100), nullptr);
}TEST(TruthStore, AJumpTooLargeToBridgeRestartsTheHistory) {
  TruthStore s(100.0, 10);
  for (std::uint64_t k = 0; k < 5; ++k) EXPECT_EQ(s.Add(ToneTruth(k, kTs)), TruthStatus::kStored);
  EXPECT_EQ(s.Add(ToneTruth(100, kTs)), TruthStatus::kStored);
  EXPECT_EQ(s.counters().resets, 1u);
  EXPECT_EQ(s.counters().missing, 95u);
  EXPECT_EQ(s.first_seq(), 100u);
  EXPECT_EQ(s.size(), 1u);
  EXPECT_EQ(s.Get(4), nullptr);
  EXPECT_EQ(s.Get(100)->seq, 100u);
  EXPECT_EQ(s.counters().stored, 6u);
}

TEST(TruthStore, InterpolatesEveryKnownOrderAndRefusesUnknownOnes) {
  TruthStore s(100.0);
  for (std::uint64_t k = 0; k < 10; ++k) s.Add(ToneTruth(k, kTs));
  const TruthSample a = ToneTruth(3, kTs), b = ToneTruth(4, kTs);
  EXPECT_EQ(s.Interpolate(3.0, 1), a.d[1]);  // on a sample: its value exactly
  EXPECT_NEAR(s.Interpolate(3.25, 2), a.d[2] + 0.25 * (b.d[2] - a.d[2]), 1e-9);
  EXPECT_TRUE(std::isnan(s.Interpolate(3.5, 4)));  // the tone has no 4th derivative here (NaN)
  EXPECT_TRUE(std::isnan(s.Interpolate(3.5, kTruthMaxDeriv + 1)));
  EXPECT_TRUE(std::isnan(s.Interpolate(3.5, -1)));
  EXPECT_TRUE(std::isnan(s.Interpolate(9.5, 0)));   // beyond the newest
  EXPECT_TRUE(std::isnan(s.Interpolate(-0.5, 0)));
}

TEST(TruthStore, ANonFiniteTimeIsCountedNotStored) {
  TruthStore s(100.0);
  TruthSample t = ToneTruth(0, kTs);
  t.t_s = INFINITY;
  EXPECT_EQ(s.Add(t), TruthStatus::kNonFinite);
  EXPECT_TRUE(s.empty());
  EXPECT_EQ(s.counters().non_finite, 1u);
  EXPECT_EQ(s.ts_s(), 0.0);  // unknown until two consecutive samples arrived
}

TEST(TruthStore, BadSettingsAreRefused) {
  EXPECT_THROW(TruthStore(0.0), std::invalid_argument);
  EXPECT_THROW(TruthStore(-1.0), std::invalid_argument);
  EXPECT_THROW(TruthStore(NAN), std::invalid_argument);
  EXPECT_THROW(TruthStore(1.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::monitor

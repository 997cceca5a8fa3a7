#include "derivlab/lab/step_joiner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace derivlab::lab {
namespace {

using Channels = std::vector<std::pair<std::string_view, double>>;

// The controller's sets: primary x'/phi', backup x'/phi'.
StepJoinerConfig ControllerConfig() {
  StepJoinerConfig c;
  c.channels = {"x", "phi"};
  c.variant_sets = {{"x-fast", "phi-fast"}, {"x-slow", "phi-slow"}};
  c.reject_non_finite = true;
  return c;
}

// The diagnosis' single set.
StepJoinerConfig DiagnosisConfig() {
  StepJoinerConfig c;
  c.channels = {"x", "phi"};
  c.variant_sets = {{"diag-x", "diag-phi"}};
  return c;
}

struct Fixture : ::testing::Test {
  std::vector<Gap> gaps;
  StepJoiner j{ControllerConfig(), [this](const Gap& g) { gaps.push_back(g); }};

  Added Meas(std::uint64_t k) {
    const Channels ch{{"x", 0.1 * k}, {"phi", 3.0 + k}, {"other", 99.0}};
    return j.AddMeasurement(k, 0.01 * k, ch);
  }
  Added Est(const char* v, std::uint64_t k, bool usable = true) {
    const double d[] = {1.0 * k, 2.0 * k};
    return j.AddEstimate(v, k, d, usable);
  }
  void Primary(std::uint64_t k) {
    Est("x-fast", k);
    Est("phi-fast", k);
  }
  void Backup(std::uint64_t k) {
    Est("x-slow", k);
    Est("phi-slow", k);
  }
  std::vector<std::uint64_t> Drain() {
    std::vector<std::uint64_t> out;
    while (auto s = j.Next()) out.push_back(s->seq);
    return out;
  }
};

TEST_F(Fixture, InOrderStepsComeOutJoinedWithTheirValues) {
  for (std::uint64_t k = 0; k < 3; ++k) {
    ASSERT_EQ(Meas(k), Added::kAccepted);
    Primary(k);
    auto s = j.Next();
    ASSERT_TRUE(s);
    EXPECT_EQ(s->seq, k);
    EXPECT_DOUBLE_EQ(s->t_s, 0.01 * k);
    ASSERT_EQ(s->values.size(), 2u);
    EXPECT_DOUBLE_EQ(s->values[0], 0.1 * k);  // channel order of the config, not the message
    EXPECT_DOUBLE_EQ(s->values[1], 3.0 + k);
    const auto* x = s->estimate(j.VariantIndex("x-fast"));
    ASSERT_NE(x, nullptr);
    EXPECT_DOUBLE_EQ(x->D(1), 2.0 * k);
    EXPECT_TRUE(std::isnan(x->D(2)));  // above the order
    EXPECT_EQ(s->estimate(j.VariantIndex("x-slow")), nullptr);
    EXPECT_FALSE(s->bridged);
    EXPECT_FALSE(j.Next());
  }
  EXPECT_EQ(j.next_seq(), 3u);
  EXPECT_EQ(j.gaps(), 0u);
  EXPECT_TRUE(gaps.empty());
}

TEST_F(Fixture, WaitsForEveryPartOfTheSelectedSet) {
  Meas(0);
  EXPECT_FALSE(j.Next());
  Est("x-fast", 0);
  EXPECT_FALSE(j.Next());
  EXPECT_TRUE(j.WaitingFor(j.VariantIndex("phi-fast")));
  EXPECT_FALSE(j.WaitingFor(j.VariantIndex("x-fast")));
  Backup(0);  // the other set does not complete it
  EXPECT_FALSE(j.Next());
  Est("phi-fast", 0);
  EXPECT_EQ(Drain(), std::vector<std::uint64_t>{0});
}

TEST_F(Fixture, OutOfOrderArrivalIsHandedOutInOrder) {
  for (std::uint64_t k : {2u, 1u}) {
    Primary(k);
    Meas(k);
  }
  // Steps 1 and 2 are complete, step 0 has nothing yet: a missing measurement is skipped
  // only once a later one is here, and here that is so.
  Primary(0);
  Meas(0);
  EXPECT_EQ(Drain(), (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_EQ(j.gaps(), 0u);
  EXPECT_TRUE(gaps.empty());
}

TEST_F(Fixture, EstimatesBeforeTheirMeasurementWaitForIt) {
  Primary(0);
  Primary(1);
  EXPECT_FALSE(j.Next());
  EXPECT_FALSE(j.WaitedS());
  Meas(1);
  Meas(0);
  EXPECT_EQ(Drain(), (std::vector<std::uint64_t>{0, 1}));
  EXPECT_EQ(j.gaps(), 0u);
}

TEST_F(Fixture, DuplicatesAndLateSamplesAreRefused) {
  EXPECT_EQ(Meas(0), Added::kAccepted);
  EXPECT_EQ(Meas(0), Added::kDuplicate);
  EXPECT_EQ(Est("x-fast", 0), Added::kAccepted);
  const double other[] = {7.0, 7.0};
  EXPECT_EQ(j.AddEstimate("x-fast", 0, other, true), Added::kDuplicate);
  Est("phi-fast", 0);
  auto s = j.Next();
  ASSERT_TRUE(s);
  EXPECT_DOUBLE_EQ(s->estimate(j.VariantIndex("x-fast"))->D(1), 0.0);  // the first one kept
  EXPECT_EQ(Meas(0), Added::kLate);
  EXPECT_EQ(Est("phi-fast", 0), Added::kLate);
  EXPECT_EQ(Est("unknown", 5), Added::kUnknownVariant);
}

TEST_F(Fixture, BadMeasurementsAreRefusedWithTheirReason) {
  const Channels no_phi{{"x", 1.0}};
  EXPECT_EQ(j.AddMeasurement(0, 0.0, no_phi), Added::kMissingChannel);
  const Channels nan_x{{"x", std::nan("")}, {"phi", 0.0}};
  EXPECT_EQ(j.AddMeasurement(0, 0.0, nan_x), Added::kNonFinite);
  const Channels ok{{"x", 0.0}, {"phi", 0.0}};
  EXPECT_EQ(j.AddMeasurement(0, std::numeric_limits<double>::infinity(), ok), Added::kNonFinite);
  EXPECT_EQ(j.AddMeasurement(0, 0.0, ok), Added::kAccepted);  // the refused ones left no trace

  StepJoiner lenient(DiagnosisConfig());  // reject_non_finite off: kept for the caller to judge
  EXPECT_EQ(lenient.AddMeasurement(0, 0.0, nan_x), Added::kAccepted);
}

TEST_F(Fixture, AMissingMeasurementIsSkippedOnceALaterOneIsHere) {
  Meas(0);
  Primary(0);
  Primary(1);  // step 1's measurement was lost
  EXPECT_EQ(Drain(), std::vector<std::uint64_t>{0});
  EXPECT_FALSE(j.Next());  // nothing later yet: wait (a lockstep plant never sends ahead)
  Meas(3);
  Primary(3);
  EXPECT_EQ(Drain(), std::vector<std::uint64_t>{3});
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0].first, 1u);
  EXPECT_EQ(gaps[0].last, 2u);
  EXPECT_EQ(gaps[0].resume, 3u);
  EXPECT_EQ(gaps[0].reason, GapReason::kNoMeasurement);
  EXPECT_EQ(j.gaps(), 2u);
  EXPECT_EQ(Est("x-fast", 1), Added::kLate);
  EXPECT_EQ(Meas(2), Added::kLate);
}

TEST_F(Fixture, AJoinFromStepZeroCountsStepsBeforeTheFirstSampleAsGaps) {
  Meas(5);
  Primary(5);
  EXPECT_EQ(Drain(), std::vector<std::uint64_t>{5});
  EXPECT_EQ(j.gaps(), 5u);
}

TEST(StepJoinerStartTest, StartingAtTheFirstSampleHasNoGapBeforeIt) {
  StepJoinerConfig c = DiagnosisConfig();
  c.start_at_first_sample = true;
  StepJoiner d(c);
  const Channels ch{{"x", 0.0}, {"phi", 0.0}};
  const double e[] = {0.0, 1.0, 2.0};
  d.AddEstimate("diag-x", 6, e, true);
  d.AddEstimate("diag-phi", 6, e, true);
  EXPECT_FALSE(d.Next());  // no measurement yet: wait
  // A lower step arrives before anything went out: not late, and the join starts there.
  EXPECT_EQ(d.AddMeasurement(5, 0.05, ch), Added::kAccepted);
  d.AddEstimate("diag-x", 5, e, true);
  d.AddEstimate("diag-phi", 5, e, true);
  d.AddMeasurement(6, 0.06, ch);
  auto s = d.Next();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->seq, 5u);
  s = d.Next();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->seq, 6u);
  EXPECT_EQ(d.gaps(), 0u);
  EXPECT_EQ(d.next_seq(), 7u);
  EXPECT_EQ(d.AddMeasurement(4, 0.04, ch), Added::kLate);
}

TEST_F(Fixture, MissingEstimatesOfTheFirstStepsAreSkippedWithoutBridging) {
  // The estimators published steps 0..2 before this reader matched them.
  for (std::uint64_t k = 0; k < 3; ++k) Meas(k);
  EXPECT_FALSE(j.Next());  // no later complete step: wait
  Meas(3);
  Primary(3);
  EXPECT_EQ(Drain(), std::vector<std::uint64_t>{3});
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0].first, 0u);
  EXPECT_EQ(gaps[0].last, 2u);
  EXPECT_EQ(gaps[0].reason, GapReason::kNoEstimates);
  EXPECT_EQ(j.gaps(), 3u);
}

TEST_F(Fixture, BridgingHandsOutAnIncompleteStepOnceALaterOneIsComplete) {
  Meas(0);
  Primary(0);
  ASSERT_TRUE(j.Next());
  j.AllowBridging(true);
  Meas(1);
  Est("x-fast", 1);  // phi' of step 1 never comes
  EXPECT_FALSE(j.Next());
  Meas(2);
  Primary(2);
  auto s = j.Next();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->seq, 1u);
  EXPECT_TRUE(s->bridged);
  EXPECT_NE(s->estimate(j.VariantIndex("x-fast")), nullptr);
  EXPECT_EQ(s->estimate(j.VariantIndex("phi-fast")), nullptr);
  s = j.Next();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->seq, 2u);
  EXPECT_FALSE(s->bridged);
  EXPECT_EQ(j.gaps(), 1u);
  EXPECT_TRUE(gaps.empty());  // a bridged step is not a skipped range
}

TEST_F(Fixture, AVariantThatNeverComesHoldsTheStepUntilALaterStepIsComplete) {
  StepJoiner d(DiagnosisConfig());
  const Channels ch{{"x", 0.0}, {"phi", 0.0}};
  const double e[] = {0.0, 1.0, 2.0};
  for (std::uint64_t k = 0; k < 5; ++k) {
    d.AddMeasurement(k, 0.01 * k, ch);
    d.AddEstimate("diag-x", k, e, true);  // diag-phi never publishes
  }
  EXPECT_FALSE(d.Next());
  EXPECT_EQ(d.next_seq(), 0u);
  EXPECT_TRUE(d.WaitingFor(d.VariantIndex("diag-phi")));
  EXPECT_EQ(d.gaps(), 0u);
}

TEST_F(Fixture, AnUnusableEstimateCompletesItsStep) {
  Meas(0);
  Est("x-fast", 0, false);  // not ready: no other will come for this step
  Est("phi-fast", 0);
  auto s = j.Next();
  ASSERT_TRUE(s);
  const auto* x = s->estimate(j.VariantIndex("x-fast"));
  ASSERT_NE(x, nullptr);
  EXPECT_FALSE(x->usable);
  EXPECT_TRUE(std::isnan(x->D(1)));
}

TEST_F(Fixture, SwitchingToTheBackupSetCompletesStepsWithTheBackupOnly) {
  Meas(0);
  Primary(0);
  Backup(0);
  ASSERT_TRUE(j.Next());
  Meas(1);
  Backup(1);  // the primary estimator died
  EXPECT_FALSE(j.Next());
  j.SelectVariantSet(1);
  auto s = j.Next();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->seq, 1u);
  EXPECT_DOUBLE_EQ(s->estimate(j.VariantIndex("phi-slow"))->D(1), 2.0);
  EXPECT_THROW(j.SelectVariantSet(2), std::out_of_range);
}

TEST_F(Fixture, WithoutEstimatesRequiredTheMeasurementAloneCompletes) {
  j.RequireEstimates(false);  // safe stop: commands go on without velocities
  Meas(0);
  Meas(1);
  EXPECT_EQ(Drain(), (std::vector<std::uint64_t>{0, 1}));
  EXPECT_EQ(j.gaps(), 0u);
}

TEST_F(Fixture, WaitedCountsFromTheMeasurementAndRestarts) {
  const auto t0 = StepJoiner::Clock::now();
  const Channels ch{{"x", 0.0}, {"phi", 0.0}};
  j.AddMeasurement(0, 0.0, ch, t0);
  EXPECT_NEAR(*j.WaitedS(t0 + std::chrono::milliseconds(1500)), 1.5, 1e-9);
  j.RestartWait(t0 + std::chrono::seconds(1));
  EXPECT_NEAR(*j.WaitedS(t0 + std::chrono::milliseconds(1500)), 0.5, 1e-9);
}

TEST(StepJoinerConfigTest, BadConfigsNameTheField) {
  auto expect_error = [](StepJoinerConfig c, const std::string& what) {
    try {
      StepJoiner j(std::move(c));
      ADD_FAILURE() << "no error for " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  StepJoinerConfig c = DiagnosisConfig();
  c.channels.clear();
  expect_error(c, "channels");
  c = DiagnosisConfig();
  c.channels = {"x", "x"};
  expect_error(c, "\"x\" repeated");
  c = DiagnosisConfig();
  c.variant_sets.clear();
  expect_error(c, "variant_sets");
  c = DiagnosisConfig();
  c.variant_sets = {{}};
  expect_error(c, "variant_sets[0]");
  c = DiagnosisConfig();
  c.variant_sets = {{"a", ""}};
  expect_error(c, "empty variant id");
  StepJoiner j(DiagnosisConfig());
  EXPECT_THROW(j.VariantIndex("nope"), std::invalid_argument);
}

TEST(StepJoinerConfigTest, AVariantInSeveralSetsHasOneIndex) {
  StepJoinerConfig c;
  c.channels = {"x"};
  c.variant_sets = {{"a", "b"}, {"a", "c"}};
  StepJoiner j(c);
  EXPECT_EQ(j.variants(), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(j.VariantIndex("c"), 2u);
}

}  // namespace
}  // namespace derivlab::lab

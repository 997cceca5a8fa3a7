#include "derivlab/monitor/variant_tracker.h"

#include <cmath>

#include <gtest/gtest.h>

#include "derivlab/estimator/theory.h"
#include "derivlab/monitor/monitor.h"
#include "synthetic.h"

namespace derivlab::monitor {
namespace {
using testing::NoisyTone;
using testing::ToneEstimator;
using testing::ToneTruth;

constexpr double kTs = 1e-3;

MonitorConfig Config() {
  MonitorConfig c;
  c.tracker.delay_window_s = 3.0;
  c.tracker.record_s = 5.0;
  return c;
}

TEST(VariantTracker, MeasuresHalfTheWindowForMEqualsJAndNoDelayForMEqualsJPlusOne) {
  const std::size_t count = 20000;
  const double sigma = 0.01;
  const auto y = NoisyTone(count, kTs, sigma, 42);
  const ToneEstimator lin{1, 1, 50, kTs, sigma};
  const ToneEstimator quad{1, 2, 50, kTs, sigma};
  Monitor m(Config());
  for (std::uint64_t k = 0; k < count; ++k) {
    m.OnTruth("x1", ToneTruth(k, kTs));
    m.OnEstimate("lin", "x1", lin.At(y, k));
    m.OnEstimate("quad", "x1", quad.At(y, k));
  }
  const auto s = m.Summaries();
  ASSERT_EQ(s.size(), 2u);
  const VariantSummary& a = s[0];
  const VariantSummary& b = s[1];
  EXPECT_EQ(a.id, "lin");
  EXPECT_EQ(a.received, count);
  EXPECT_EQ(a.not_ready, 50u);
  EXPECT_EQ(a.matched, count - 50);
  EXPECT_EQ(a.sequence_gaps, 0u);
  // Delay: T/2 = 25 ms within a sample for M = j. For M = j+1 nearly none: what is left is the
  // fit's phase lag at the 3.1 Hz tone that dominates x' (1.6 ms by its frequency response;
  // 0.3 ms at 1.3 Hz), so well under 2 samples.
  EXPECT_NEAR(a.delay_measured_s, 0.025, 1e-3);
  EXPECT_DOUBLE_EQ(a.delay_predicted_s, 0.025);
  EXPECT_NEAR(b.delay_measured_s, 0.0, 2e-3);
  // Noise: σ·‖h‖ within a few percent (1σ of the std estimate ≈ 2 % for 20 000 samples).
  EXPECT_NEAR(a.noise_std_measured / a.noise_std_predicted, 1.0, 0.08);
  EXPECT_NEAR(b.noise_std_measured / b.noise_std_predicted, 1.0, 0.08);
  EXPECT_GT(b.noise_std_predicted, a.noise_std_predicted);  // M = j+1 is noisier
  // RMSE of the lagging M = j is dominated by its delay (|x''|·T/2), far above its noise.
  EXPECT_GT(a.rmse, 5 * a.noise_std_measured);
  EXPECT_LT(b.rmse, 3 * b.noise_std_measured);
  EXPECT_DOUBLE_EQ(a.latency_p50_s, 1e-4);
  EXPECT_EQ(a.latency_count, count - 50);  // not-ready estimates carried no latency here
}

// The other families, run as the estimator runs them (estimator::MakeDifferentiator) on the
// noisy tone: a linear one's noise is measured through its impulse response and matches the
// prediction from it (theory::NoiseGain); Levant's is measured from the error's high-pass part
// and has no prediction; a change of family starts a segment of its own.
TEST(VariantTracker, EveryFamilyHasANoiseFigureAndOnlyTheLinearOnesAPrediction) {
  const std::size_t count = 12000;
  const double sigma = 0.01;
  const auto y = NoisyTone(count, kTs, sigma, 5);
  estimator::DifferentiatorSpec kalman;
  kalman.family = estimator::Family::kKalman;
  kalman.ts_s = kTs;
  kalman.q = 1e3;
  kalman.r_var = sigma * sigma;
  estimator::DifferentiatorSpec levant;
  levant.family = estimator::Family::kLevant;
  levant.ts_s = kTs;
  levant.lipschitz = 2000.0;  // above the tone's third derivative (about 1.3e3 at most)
  Monitor m(Config());
  for (const auto& spec : {kalman, levant}) {
    auto diff = estimator::MakeDifferentiator(spec);
    const auto h = diff->ImpulseResponse();
    const double predicted = h ? sigma * std::sqrt(estimator::theory::NoiseGain(*h)) : NAN;
    const std::string id = estimator::ToString(spec.family);
    for (std::uint64_t k = 0; k < count; ++k) {
      if (id == "kalman") m.OnTruth("x1", ToneTruth(k, kTs));
      diff->Push(k * kTs, y[k]);
      const auto& est = diff->Current();
      EstimateSample e;
      e.source_seq = k;
      e.sample_time_s = k * kTs;
      e.deriv = 1;
      e.order = est.order;
      e.family = spec.family;
      e.params.q = spec.q;
      e.params.r_var = spec.r_var;
      e.params.lipschitz = spec.lipschitz;
      e.predicted_std = predicted;
      e.predicted_delay_s = h ? estimator::theory::Delay(*h, kTs, 1) : NAN;
      e.quality = est.ready() ? EstimateQuality::kReady : EstimateQuality::kNotReady;
      e.value = est.ready() ? est.d[1] : NAN;
      m.OnEstimate(id, "x1", e);
    }
  }
  const auto s = m.Summaries();
  ASSERT_EQ(s.size(), 2u);
  const VariantSummary& k = s[0];
  const VariantSummary& l = s[1];
  ASSERT_EQ(k.id, "kalman");
  EXPECT_EQ(k.design.family, estimator::Family::kKalman);
  EXPECT_EQ(k.params, "r=2 q=1000 r_var=0.0001");
  EXPECT_NEAR(k.noise_std_measured / k.noise_std_predicted, 1.0, 0.08);
  EXPECT_NEAR(k.delay_measured_s, k.delay_predicted_s, 2e-3);
  ASSERT_EQ(l.id, "levant");
  EXPECT_TRUE(std::isnan(l.noise_std_predicted));
  EXPECT_TRUE(std::isnan(l.delay_predicted_s));
  EXPECT_TRUE(std::isfinite(l.noise_std_measured));
  EXPECT_GT(l.noise_std_measured, 0.0);
  // Its high-pass part is noise, not the tone's slow error: below the RMS error it comes from.
  EXPECT_LT(l.noise_std_measured, l.rmse * 1.5);
  EXPECT_EQ(l.params, "order=2 L=2000");
}

TEST(VariantTracker, AChangeOfFamilyStartsASegment) {
  Monitor m(Config());
  for (std::uint64_t k = 0; k < 400; ++k) {
    m.OnTruth("x1", ToneTruth(k, kTs));
    EstimateSample e;
    e.source_seq = k;
    e.deriv = 1;
    e.order = 1;
    e.value = testing::Tone(k * kTs, 1);
    if (k < 200) {
      e.window_s = e.eval_offset_s = 0.05;
    } else {
      e.family = estimator::Family::kKalman;
    }
    m.OnEstimate("v", "x1", e);
  }
  const auto v = m.Summaries().at(0);
  ASSERT_EQ(v.segments.size(), 2u);
  EXPECT_EQ(v.segments[0].design.family, estimator::Family::kLeastSquares);
  EXPECT_EQ(v.segments[1].design.family, estimator::Family::kKalman);
  EXPECT_EQ(v.segments[1].first_seq, 200u);
}

TEST(VariantTracker, MeasuresAPureKnownDelayAndItsNoise) {
  // The "estimate" is the true derivative 40 samples late plus white noise of std 0.05.
  Monitor m(Config());
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (std::uint64_t k = 0; k < 8000; ++k) {
    m.OnTruth("c", ToneTruth(k, kTs));
    if (k < 40) continue;
    EstimateSample e;
    e.source_seq = k;
    e.deriv = 1;
    e.order = 1;
    e.window_s = 0.08;
    e.eval_offset_s = 0.08;
    e.value = testing::Tone((k - 40) * kTs, 1) + noise(rng);
    m.OnEstimate("late", "c", e);
  }
  const auto v = m.Summaries().at(0);
  EXPECT_NEAR(v.delay_measured_s, 0.040, 2e-4);
  // After the delay is taken out only the added noise is left.
  EXPECT_NEAR(v.error_std_aligned, 0.05, 0.003);
}

TEST(VariantTracker, CenterEvaluationIsMeasuredAgainstItsEvaluationPoint) {
  // M = j evaluated at the window centre has no delay behind its evaluation point.
  const std::size_t count = 8000;
  const auto y = NoisyTone(count, kTs, 0.0, 1);
  ToneEstimator c{1, 1, 60, kTs, 0.0};
  c.h = LsFirWeights(60, kTs, 1, 1, 0.030);
  Monitor m(Config());
  for (std::uint64_t k = 0; k < count; ++k) {
    m.OnTruth("x", ToneTruth(k, kTs));
    EstimateSample e = c.At(y, k);
    e.eval_offset_s = 0.030;
    e.predicted_delay_s = 0.0;
    m.OnEstimate("mid", "x", e);
  }
  const auto v = m.Summaries().at(0);
  EXPECT_NEAR(v.delay_measured_s, 0.0, 5e-4);
  // Compared at its own instant the centred fit is close (cubic bias only, ~0.3 at most here),
  // while the same fit judged at the newest sample would be off by x''·T/2 ≈ 7.
  EXPECT_LT(v.rmse, 0.5);
}

TEST(VariantTracker, EstimatesArrivingBeforeTheirTruthAreAlignedLater) {
  const std::size_t count = 6000;
  const auto y = NoisyTone(count, kTs, 0.0, 1);
  const ToneEstimator lin{1, 1, 30, kTs, 0.0};
  Monitor m(Config());
  // Every estimate arrives 200 samples before its truth.
  for (std::uint64_t k = 0; k < count + 200; ++k) {
    if (k < count) m.OnEstimate("v", "x", lin.At(y, k));
    if (k >= 200) m.OnTruth("x", ToneTruth(k - 200, kTs));
  }
  const auto v = m.Summaries().at(0);
  EXPECT_EQ(v.matched, count - 30);
  EXPECT_EQ(v.unmatched, 0u);
  EXPECT_NEAR(v.delay_measured_s, 0.015, 1e-3);
}

TEST(VariantTracker, CountsGapsDuplicatesAndOutOfOrderEstimates) {
  TrackerConfig cfg;
  VariantTracker t("v", "x", cfg);
  auto est = [](std::uint64_t seq, std::uint64_t source_seq) {
    EstimateSample e;
    e.seq = seq;
    e.source_seq = source_seq;
    e.value = 1.0;
    e.window_s = 0.01;
    e.eval_offset_s = 0.01;
    return e;
  };
  // Output counter 1, 2, 3, (4, 5 lost), 6, 6 again, 5 late, 7, (8..10 lost), 11.
  const std::uint64_t seqs[] = {1, 2, 3, 6, 6, 5, 7, 11};
  for (std::uint64_t s : seqs) t.Offer(est(s, 100 + s));
  // The estimator restarted: its counter starts again at 1 while the plant went on.
  t.OnNewWriter();
  t.Offer(est(1, 150));
  EstimateSample rejected = est(2, 150);  // input rejected (duplicate input): no value
  rejected.quality = EstimateQuality::kRejected;
  t.Offer(rejected);
  TruthStore truth(10.0);
  const auto v = t.Summary(truth);
  EXPECT_EQ(v.received, 10u);
  EXPECT_EQ(v.sequence_gaps, 2u + 3u);  // 4, 5 and 8, 9, 10
  EXPECT_EQ(v.gap_events, 2u);
  EXPECT_EQ(v.duplicates, 1u);
  EXPECT_EQ(v.out_of_order, 1u);
  EXPECT_EQ(v.rejected, 1u);
  // Sources 101, 102, 103, 106, 107, 111, 150: 104, 105, 108..110 and 112..149 skipped.
  EXPECT_EQ(v.source_gaps, 2u + 3u + 38u);
  EXPECT_EQ(v.source_out_of_order, 0u);
  EXPECT_EQ(v.writer_changes, 1u);
}

TEST(VariantTracker, WithoutAnOutputCounterTheSourceSequenceIsJudged) {
  VariantTracker t("v", "x", TrackerConfig{});
  EstimateSample e;
  e.window_s = 0.01;
  e.eval_offset_s = 0.01;
  for (std::uint64_t s : {10, 11, 12, 15, 15, 14, 16}) {
    e.source_seq = s;
    t.Offer(e);
  }
  const auto v = t.Summary(TruthStore(1.0));
  EXPECT_EQ(v.sequence_gaps, 2u);
  EXPECT_EQ(v.duplicates, 1u);
  EXPECT_EQ(v.out_of_order, 1u);
}

TEST(VariantTracker, NonFiniteEstimatesAreCountedNotUsed) {
  Monitor m(Config());
  for (std::uint64_t k = 0; k < 100; ++k) m.OnTruth("x", ToneTruth(k, kTs));
  EstimateSample e;
  e.source_seq = 50;
  e.window_s = 0.01;
  e.eval_offset_s = 0.01;
  e.value = NAN;
  m.OnEstimate("v", "x", e);
  e.source_seq = 51;
  e.value = testing::Tone(51 * kTs, 1);
  m.OnEstimate("v", "x", e);
  const auto v = m.Summaries().at(0);
  EXPECT_EQ(v.received, 2u);
  EXPECT_EQ(v.matched, 1u);
  EXPECT_NEAR(v.rmse, 0.0, 1e-12);
}

TEST(VariantTracker, AVariantWhoseEveryInputIsRejectedShowsItsDesignNotZeros) {
  Monitor m(Config());
  for (std::uint64_t k = 0; k < 100; ++k) m.OnTruth("x", ToneTruth(k, kTs));
  EstimateSample e;
  e.deriv = 1;
  e.order = 2;
  e.window_s = 0.05;
  e.eval_offset_s = 0.05;
  e.value = NAN;
  e.quality = EstimateQuality::kRejected;
  for (std::uint64_t s = 1; s <= 20; ++s) {
    e.seq = e.source_seq = s;
    m.OnEstimate("v", "x", e);
  }
  const auto v = m.Summaries().at(0);
  EXPECT_EQ(v.rejected, 20u);
  EXPECT_EQ(v.matched, 0u);
  EXPECT_EQ(v.design.deriv, 1);
  EXPECT_EQ(v.design.order, 2);
  EXPECT_DOUBLE_EQ(v.design.window_s, 0.05);
}

TEST(VariantTracker, AHotSwapStartsANewSegmentWithTheNewDesignsDelay) {
  const std::size_t count = 24000;
  const double sigma = 0.005;
  const auto y = NoisyTone(count, kTs, sigma, 9);
  const ToneEstimator lin{1, 1, 50, kTs, sigma};
  const ToneEstimator quad{1, 2, 50, kTs, sigma};
  Monitor m(Config());
  for (std::uint64_t k = 0; k < count; ++k) {
    m.OnTruth("x1", ToneTruth(k, kTs));
    const bool swapped = k >= 8000 && k < 16000;  // M = 1, then M = 2, then back
    m.OnEstimate("v", "x1", swapped ? quad.At(y, k) : lin.At(y, k));
  }
  const auto v = m.Summaries().at(0);
  ASSERT_EQ(v.segments.size(), 3u);
  EXPECT_EQ(v.segments[1].first_seq, 8000u);
  EXPECT_EQ(v.segments[1].design.order, 2);
  EXPECT_NEAR(v.segments[0].delay_measured_s, 0.025, 1e-3);
  EXPECT_NEAR(v.segments[1].delay_measured_s, 0.0, 2e-3);  // see the test above
  EXPECT_NEAR(v.segments[2].delay_measured_s, 0.025, 1e-3);
  EXPECT_NEAR(v.segments[1].noise_std_measured / quad.PredictedStd(), 1.0, 0.1);
  EXPECT_EQ(v.design.order, 1);
  EXPECT_NEAR(v.delay_measured_s, 0.025, 1e-3);
  EXPECT_EQ(v.sequence_gaps, 0u);
}

TEST(VariantTracker, LivelinessLostAndBack) {
  VariantTracker t("v", "x", TrackerConfig{});
  TruthStore truth(1.0);
  EXPECT_EQ(t.Summary(truth).liveliness, Liveliness::kUnknown);
  t.SetAlive(false);  // not yet alive: no loss
  EXPECT_EQ(t.Summary(truth).liveliness_lost, 0u);
  t.SetAlive(true);
  EXPECT_EQ(t.Summary(truth).liveliness, Liveliness::kAlive);
  t.SetAlive(false);
  t.SetAlive(false);
  EXPECT_EQ(t.Summary(truth).liveliness, Liveliness::kLost);
  t.SetAlive(true);
  EXPECT_EQ(t.Summary(truth).liveliness, Liveliness::kBack);
  t.SetAlive(false);
  const auto v = t.Summary(truth);
  EXPECT_EQ(v.liveliness_lost, 2u);
  // Removed on purpose: not a loss; an estimate later makes it alive again.
  t.SetAlive(true);
  t.MarkRemoved();
  EXPECT_EQ(t.Summary(truth).liveliness, Liveliness::kRemoved);
  t.SetAlive(false);
  EXPECT_EQ(t.Summary(truth).liveliness_lost, 2u);
  t.SetAlive(true);
  EXPECT_EQ(t.Summary(truth).liveliness, Liveliness::kAlive);
  t.AddDeadlineMisses(3);
  EXPECT_EQ(t.Summary(truth).deadline_misses, 3u);
}

TEST(TrackerConfig, BadValuesNameTheField) {
  TrackerConfig c;
  c.delay_window_s = 0;
  try {
    c.Validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("delay_window_s"), std::string::npos);
  }
  c = TrackerConfig{};
  c.delay_search_max_s = -0.2;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::monitor

// The design assistant (Section IV): its recommendation is the minimum of its own predicted
// error curves, the use decides the orders and the delay, the noise and bias terms are the
// estimator's, and on Chen's x1 (the paper's Section V-A signal, with noise) the recommended
// window's measured error is close to the best window a brute-force scan measures.
#include "derivlab/analysis/design_assistant.h"
#include "derivlab/analysis/tune.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <span>

#include "derivlab/chen/chen.h"
#include "derivlab/estimator/design.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::analysis {
namespace {

AssistantSpec Spec(DesignUse use) {
  AssistantSpec s;
  s.deriv = 1;
  s.ts_s = 1e-3;
  s.sigma = 0.01;
  s.use = use;
  s.bounds = {{2, 2e3}, {3, 2e5}, {4, 2e7}};
  s.max_n = 2000;
  return s;
}

// Every candidate of every usable order, and the whole windows next to the recommendation,
// predict at least the recommended error.
void ExpectRecommendationIsTheMinimum(const AssistantSpec& spec) {
  const AssistantResult r = RunDesignAssistant(spec);
  const Candidate& rec = r.recommended;
  int usable = 0;
  for (const OrderSearch& o : r.orders) {
    if (!o.usable) continue;
    ++usable;
    EXPECT_GE(o.best.predicted_rms, rec.predicted_rms * (1 - 1e-12));
    for (const Candidate& c : o.curve) {
      EXPECT_GE(c.predicted_rms, rec.predicted_rms * (1 - 1e-12)) << "M " << c.order << " n " << c.n;
      EXPECT_GE(c.predicted_rms, o.best.predicted_rms * (1 - 1e-12)) << "M " << c.order << " n " << c.n;
    }
  }
  ASSERT_GT(usable, 0);
  const int step = spec.use == DesignUse::kOffline ? 2 : 1;
  for (int d : {-step, step}) {
    const auto c = PredictCandidate(spec, rec.order, rec.n + d);
    ASSERT_TRUE(c.has_value());
    const bool delay_ok = !spec.max_delay_s || c->delay_s <= *spec.max_delay_s + 1e-12;
    if (delay_ok) {
      EXPECT_GE(c->predicted_rms, rec.predicted_rms) << "n " << rec.n + d;
    }
  }
  // The curve has a real minimum inside: both neighbours rise.
  EXPECT_FALSE(std::find_if(r.orders.begin(), r.orders.end(), [&](const OrderSearch& o) {
                 return o.order == rec.order;
               })->best_at_edge);
  EXPECT_FALSE(r.why.empty());
}

TEST(DesignAssistant, RecommendationIsTheMinimumOfThePredictedCurves) {
  ExpectRecommendationIsTheMinimum(Spec(DesignUse::kClosedLoop));
  ExpectRecommendationIsTheMinimum(Spec(DesignUse::kOffline));
  AssistantSpec online = Spec(DesignUse::kOnline);
  ExpectRecommendationIsTheMinimum(online);
  online.max_delay_s = 0.2;
  ExpectRecommendationIsTheMinimum(online);
}

TEST(DesignAssistant, TheUseDecidesOrdersEvaluationPointAndDelay) {
  const AssistantResult closed = RunDesignAssistant(Spec(DesignUse::kClosedLoop));
  EXPECT_GE(closed.recommended.order, 2);
  EXPECT_EQ(closed.recommended.delay_s, 0.0);
  EXPECT_FALSE(closed.orders[0].usable);  // M = j = 1

  AssistantSpec online = Spec(DesignUse::kOnline);
  online.max_delay_s = 0.004;
  const AssistantResult r = RunDesignAssistant(online);
  ASSERT_TRUE(r.orders[0].usable);
  for (const Candidate& c : r.orders[0].curve) {
    EXPECT_LE(c.delay_s, 0.004 + 1e-12);
    EXPECT_NEAR(c.delay_s, c.window_s / 2, 1e-12);  // Theorem 1
  }
  online.max_delay_s = 0.0;  // no window of M = 1 has no delay
  const AssistantResult none = RunDesignAssistant(online);
  EXPECT_FALSE(none.orders[0].usable);
  EXPECT_GE(none.recommended.order, 2);

  const AssistantResult off = RunDesignAssistant(Spec(DesignUse::kOffline));
  EXPECT_NEAR(off.recommended.delay_s, 0.0, 1e-12);
  EXPECT_EQ(off.recommended.n % 2, 0);
  EXPECT_EQ(off.orders[0].at.kind, estimator::EvalPoint::Kind::kCenter);
  // A centred M = 1 and M = 2 estimate the slope with the same weights: the lower order wins.
  EXPECT_EQ(off.recommended.order, 1);
}

TEST(DesignAssistant, NoiseIsTheEstimatorsAndBiasFollowsTheTaylorTerm) {
  AssistantSpec s = Spec(DesignUse::kOffline);
  const int n = 200;
  const auto c = PredictCandidate(s, 1, n);
  ASSERT_TRUE(c.has_value());
  const estimator::Design d(
      estimator::DesignSpec{1, 1, n, s.ts_s, estimator::EvalPoint::Center()});
  EXPECT_DOUBLE_EQ(c->noise, s.sigma * std::sqrt(d.NoiseGainExact()));
  // The centred least-squares slope: estimate − x' = x'''·T²/40 (continuous limit).
  const double t = n * s.ts_s;
  EXPECT_NEAR(c->bias, t * t / 40 * s.bounds.at(3), 0.02 * c->bias);
  EXPECT_DOUBLE_EQ(c->predicted_rms, std::hypot(c->bias, c->noise));

  // Online M = 1 against the truth T/2 earlier: its residual is the centred one.
  AssistantSpec on = Spec(DesignUse::kOnline);
  const auto late = PredictCandidate(on, 1, n);
  ASSERT_TRUE(late.has_value());
  EXPECT_NEAR(late->bias, c->bias, 0.02 * c->bias);
  EXPECT_NEAR(late->delay_s, t / 2, 1e-12);
}

TEST(DesignAssistant, AMissingBoundSkipsTheOrderAndSaysWhichIsNeeded) {
  AssistantSpec s = Spec(DesignUse::kOnline);
  s.bounds = {{3, 2e5}};
  const AssistantResult r = RunDesignAssistant(s);
  EXPECT_TRUE(r.orders[0].usable);   // M = 1: x''' after its delay
  EXPECT_TRUE(r.orders[1].usable);   // M = 2: x'''
  EXPECT_FALSE(r.orders[2].usable);  // M = 3: x^(4)
  EXPECT_NE(r.orders[2].skipped_why.find("|x^(4)|"), std::string::npos) << r.orders[2].skipped_why;

  s.bounds = {{8, 1.0}};  // no order's leading term is x^(8)
  try {
    RunDesignAssistant(s);
    FAIL() << "no order had its bound";
  } catch (const estimator::DesignError& e) {
    EXPECT_EQ(e.field(), "bound");
    EXPECT_NE(std::string(e.what()).find("K = 3"), std::string::npos) << e.what();
  }
}

TEST(DesignAssistant, BadSpecsNameTheField) {
  auto field_of = [](const AssistantSpec& s) {
    try {
      s.Validate();
    } catch (const estimator::DesignError& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  AssistantSpec s = Spec(DesignUse::kOnline);
  EXPECT_EQ(field_of(s), "(accepted)");
  s.sigma = -1;
  EXPECT_EQ(field_of(s), "sigma");
  s = Spec(DesignUse::kOffline);
  s.max_delay_s = 0.01;
  EXPECT_EQ(field_of(s), "max_delay_s");
  s = Spec(DesignUse::kOnline);
  s.bounds[1] = 3.0;  // not above j = 1
  EXPECT_EQ(field_of(s), "bound");
  s = Spec(DesignUse::kOnline);
  s.ts_s = 0;
  EXPECT_EQ(field_of(s), "ts_s");
  EXPECT_THROW(ParseDesignUse("sideways"), estimator::DesignError);
  EXPECT_EQ(ParseDesignUse("closed-loop"), DesignUse::kClosedLoop);
}

// Chen's x1, sampled every Ts with noise of std σ, the first derivative estimated online with
// the real estimator (FilterUniform: the design's FIR over the trajectory) and compared with
// the truth the estimate refers to (τ = its delay earlier). Averaged over seeds.
struct ChenCase {
  double ts_s = 1e-3;
  double sigma = 0.01;
  std::vector<ChenSample> fine;  // every Ts/2, so the truth T/2 earlier is a sample for any n
  std::vector<std::vector<double>> noisy;  // per seed, every Ts
  std::size_t first = 0;  // first sample compared (after the longest window and the start)

  ChenCase() {
    fine = SimulateChen(ChenParams{}, ts_s / 2, 4.0);
    for (std::uint64_t seed : {1, 2, 3, 4}) {
      std::mt19937_64 rng(seed);
      std::normal_distribution<double> noise(0.0, sigma);
      std::vector<double> y;
      for (std::size_t k = 0; k < fine.size(); k += 2) y.push_back(fine[k].x1 + noise(rng));
      noisy.push_back(std::move(y));
    }
    first = 1000;  // 1 s: longer than every window scanned
  }

  double MeasuredRms(int order, int n) const {
    const estimator::Design d(estimator::DesignSpec{1, order, n, ts_s, estimator::EvalPoint::End()});
    const long lag_half = std::lround(d.DelayS() / (ts_s / 2));  // τ in half-samples
    long double ss = 0.0L;
    std::size_t count = 0;
    for (const auto& y : noisy) {
      const std::vector<double> est = estimator::FilterUniform(d, y);
      for (std::size_t k = first; k < y.size(); ++k) {
        const double truth = fine[2 * k - lag_half].dx1;
        const double e = est[k] - truth;
        ss += static_cast<long double>(e) * e;
        ++count;
      }
    }
    return std::sqrt(static_cast<double>(ss / count));
  }
};

TEST(DesignAssistant, ChenRecommendationMeasuresCloseToTheBestWindow) {
  const ChenCase chen;
  // Bounds on |x1''| and |x1'''| from the noiseless trajectory.
  double b2 = 0.0, b3 = 0.0;
  for (const ChenSample& s : chen.fine) {
    b2 = std::max(b2, std::abs(s.ddx1));
    b3 = std::max(b3, std::abs(s.dddx1));
  }
  AssistantSpec spec;
  spec.deriv = 1;
  spec.ts_s = chen.ts_s;
  spec.sigma = chen.sigma;
  spec.use = DesignUse::kOnline;
  spec.max_delay_s = 0.025;  // the paper's Fig. 1: T = 0.05 s with M = 1 lags 25 ms
  spec.bounds = {{2, b2}, {3, b3}};
  spec.max_n = 400;
  const AssistantResult r = RunDesignAssistant(spec);
  const Candidate& rec = r.recommended;
  const double rec_measured = chen.MeasuredRms(rec.order, rec.n);

  // Brute force over the same orders and windows the assistant may use, measured the same way.
  double best = INFINITY;
  int best_order = 0, best_n = 0;
  for (const OrderSearch& o : r.orders) {
    if (!o.usable) continue;
    const int hi = o.curve.back().n;
    for (int n = o.curve.front().n; n <= hi; n += (n < 60 ? 1 : 4)) {
      const double m = chen.MeasuredRms(o.order, n);
      if (m < best) {
        best = m;
        best_order = o.order;
        best_n = n;
      }
    }
  }
  const auto paper = PredictCandidate(spec, 1, 50);
  ASSERT_TRUE(paper.has_value());
  const double paper_measured = chen.MeasuredRms(1, 50);
  std::printf("chen: |x1''| <= %.6g, |x1'''| <= %.6g; recommended M = %d n = %d predicted %.4g "
              "measured %.4g; brute-force best M = %d n = %d measured %.4g; the paper's Fig. 1 "
              "window T = 0.05 s (M = 1): predicted %.4g measured %.4g\n",
              b2, b3, rec.order, rec.n, rec.predicted_rms, rec_measured, best_order, best_n, best,
              paper->predicted_rms, paper_measured);
  // On this signal, which reaches its bounds only in bursts, the prediction is above the
  // measured error.
  EXPECT_LE(rec_measured, rec.predicted_rms);
  // And the recommendation measures within 2x of the best window measured (1.65x here: the
  // bias at the bound throughout picks a shorter window than the best).
  EXPECT_LE(rec_measured, 2.0 * best);
  // And it beats the paper's noiseless choice T = 0.05 s on this noisy signal, as predicted.
  EXPECT_LT(rec.predicted_rms, paper->predicted_rms);
  EXPECT_LT(rec_measured, paper_measured);
}

// The same Chen case for closed-loop use (no delay allowed: M ≥ j+1 at the newest sample),
// against what `derivlab tune` finds for least squares on the same noisy record with the truth
// at the same instant (the error a closed loop sees): the recommendation's measured error is
// below its prediction and within 2x of the tuned one.
TEST(DesignAssistant, ClosedLoopRecommendationMeasuresCloseToWhatTheTunerFinds) {
  const ChenCase chen;
  double b3 = 0.0, b4 = 0.0;
  for (std::size_t k = 1; k + 1 < chen.fine.size(); ++k) {
    b3 = std::max(b3, std::abs(chen.fine[k].dddx1));
    // The fourth derivative by a central difference of the third on the fine (Ts/2) grid.
    b4 = std::max(b4, std::abs(chen.fine[k + 1].dddx1 - chen.fine[k - 1].dddx1) / chen.ts_s);
  }
  AssistantSpec spec;
  spec.deriv = 1;
  spec.ts_s = chen.ts_s;
  spec.sigma = chen.sigma;
  spec.use = DesignUse::kClosedLoop;
  spec.bounds = {{3, b3}, {4, b4}};
  spec.max_n = 400;
  const AssistantResult r = RunDesignAssistant(spec);
  const Candidate& rec = r.recommended;

  TruthSignal signal;
  signal.name = "chen x1";
  signal.ts_s = chen.ts_s;
  signal.noise_std = chen.sigma;
  signal.first_scored = chen.first;
  signal.y = chen.noisy.front();
  for (std::size_t k = 0; k < signal.y.size(); ++k) {
    signal.t_s.push_back(static_cast<double>(k) * chen.ts_s);
    signal.truth.push_back(chen.fine[2 * k].dx1);
  }
  TuneSpec tune;
  tune.family = estimator::Family::kLeastSquares;
  tune.deriv = 1;
  tune.budget = 60;
  tune.max_window = 400;
  const TuneResult tuned = Tune(tune, signal);

  estimator::DifferentiatorSpec ls;
  ls.family = estimator::Family::kLeastSquares;
  ls.deriv = 1;
  ls.ts_s = chen.ts_s;
  ls.order = rec.order;
  ls.n = rec.n;
  const double rec_measured = ScoreRun(ls, signal).rmse;
  std::printf("chen closed loop: recommended M = %d n = %d predicted %.4g measured %.4g; "
              "tuned %s measured %.4g\n",
              rec.order, rec.n, rec.predicted_rms, rec_measured, tuned.spec.ParamsText().c_str(),
              tuned.rmse);
  EXPECT_GE(rec.order, 2);
  EXPECT_LE(rec_measured, rec.predicted_rms);
  // Within 2x of what the tuner finds (1.66x here, for the same reason as online).
  EXPECT_LE(rec_measured, 2.0 * tuned.rmse);
}

TEST(DesignAssistant, RecordingGivesSigmaWithin20Percent) {
  // A sum of sines sampled at 1 kHz with noise of std 0.05.
  const double ts = 1e-3, sigma = 0.05;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> y;
  double peak3 = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * ts;
    y.push_back(std::sin(2 * M_PI * 1.0 * t) + 0.3 * std::sin(2 * M_PI * 3.0 * t) + noise(rng));
    const double w1 = 2 * M_PI, w3 = 6 * M_PI;
    peak3 = std::max(peak3, std::abs(-w1 * w1 * w1 * std::cos(w1 * t) -
                                     0.3 * w3 * w3 * w3 * std::cos(w3 * t)));
  }
  const RecordingEstimate e = EstimateFromRecording(y, ts, {2, 3});
  EXPECT_NEAR(e.sigma, sigma, 0.2 * sigma) << e.sigma_how;
  ASSERT_EQ(e.bounds.count(3), 1u) << e.bound_how.at(3);
  // A bound: at least the true largest |x'''|, and not wildly above it.
  EXPECT_GE(e.bounds.at(3), peak3) << e.bound_how.at(3);
  EXPECT_LE(e.bounds.at(3), 4 * peak3) << e.bound_how.at(3);
  EXPECT_THROW(EstimateFromRecording(std::vector<double>(10, 1.0), ts, {2}), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::analysis

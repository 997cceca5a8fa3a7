// The tuner: the same number of runs for every family, deterministic for a seed, a small error
// where one exists (a noiseless ramp or sine), better than the untuned default on a noisy sum
// of sines; the error correlation and the total variation on hand-checked series.
#include "derivlab/analysis/tune.h"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace derivlab::analysis {
namespace {

using estimator::Family;

constexpr Family kAll[] = {Family::kLeastSquares, Family::kJacobi, Family::kKalman,
                           Family::kLevant, Family::kButterworth};

// x(t) = 1 + ½ sin(2πt) + ½ sin(2π·1.7t) on `samples` samples of `ts_s`, its derivative as the
// truth, Gaussian noise of std `noise` from `seed`, the first `warm` samples not scored.
TruthSignal Sines(double ts_s, int samples, int warm, double noise, unsigned seed) {
  TruthSignal s;
  s.name = "sines";
  s.ts_s = ts_s;
  s.first_scored = warm;
  s.noise_std = noise;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double w1 = 2 * std::numbers::pi, w2 = 1.7 * w1;
  for (int k = 0; k < samples; ++k) {
    const double t = k * ts_s;
    s.t_s.push_back(t);
    s.y.push_back(1 + 0.5 * std::sin(w1 * t) + 0.5 * std::sin(w2 * t) + noise * normal(rng));
    s.truth.push_back(0.5 * w1 * std::cos(w1 * t) + 0.5 * w2 * std::cos(w2 * t));
  }
  return s;
}

TuneSpec Spec(Family f, int budget, int max_window = 200) {
  TuneSpec s;
  s.family = f;
  s.deriv = 1;
  s.budget = budget;
  s.seed = 7;
  s.max_window = max_window;
  return s;
}

TEST(Tune, EveryFamilyGetsExactlyTheBudgetAndTheSameSeedGivesTheSameResult) {
  const TruthSignal sig = Sines(0.01, 700, 300, 0.01, 1);
  for (const Family f : kAll) {
    const TuneResult a = Tune(Spec(f, 12), sig);
    const TuneResult b = Tune(Spec(f, 12), sig);
    EXPECT_EQ(a.evaluations, 12) << estimator::ToString(f);
    EXPECT_EQ(a.history.size(), 12u) << estimator::ToString(f);
    EXPECT_EQ(a.spec.ParamsText(), b.spec.ParamsText()) << estimator::ToString(f);
    EXPECT_EQ(a.history, b.history) << estimator::ToString(f);
    // The result is the best run, and re-running it gives its cost.
    for (double c : a.history) EXPECT_LE(a.rmse, c);
    EXPECT_DOUBLE_EQ(ScoredRmse(sig, RunDifferentiator(a.spec, sig)), a.rmse);
  }
}

TEST(Tune, AnotherSeedSearchesOtherPoints) {
  const TruthSignal sig = Sines(0.01, 700, 300, 0.01, 1);
  TuneSpec s = Spec(Family::kJacobi, 12);
  const TuneResult a = Tune(s, sig);
  s.seed = 8;
  const TuneResult b = Tune(s, sig);
  EXPECT_NE(a.history, b.history);
}

TEST(Tune, LeastSquaresFindsASmallErrorOnANoiselessRampAndSine) {
  TruthSignal ramp;
  ramp.ts_s = 0.001;
  ramp.first_scored = 200;
  for (int k = 0; k < 600; ++k) {
    ramp.t_s.push_back(k * 0.001);
    ramp.y.push_back(2.0 + 3.0 * k * 0.001);
    ramp.truth.push_back(3.0);
  }
  const TuneResult r = Tune(Spec(Family::kLeastSquares, 10), ramp);
  EXPECT_LT(r.rmse, 1e-9) << r.spec.ParamsText();

  // Noiseless sines at 1 ms: the derivative's amplitude is about 8.5.
  const TuneResult s = Tune(Spec(Family::kLeastSquares, 20), Sines(0.001, 1500, 300, 0.0, 1));
  EXPECT_LT(s.rmse, 1e-3) << s.spec.ParamsText();
}

TEST(Tune, TunedLeastSquaresBeatsTheDefaultOnNoisySines) {
  const TruthSignal tuning = Sines(0.001, 2500, 500, 0.05, 1);
  const TuneSpec spec = Spec(Family::kLeastSquares, 20, 500);
  const TuneResult r = Tune(spec, tuning);
  const ParamSpace space(spec, tuning);
  const double untuned = ScoredRmse(tuning, RunDifferentiator(space.Default(), tuning));
  EXPECT_LT(r.rmse, 0.7 * untuned) << r.spec.ParamsText();
  // And on noise it was not tuned on.
  const TruthSignal other = Sines(0.001, 2500, 500, 0.05, 2);
  EXPECT_LT(ScoredRmse(other, RunDifferentiator(r.spec, other)),
            0.7 * ScoredRmse(other, RunDifferentiator(space.Default(), other)));
}

TEST(Tune, EverySpecOfTheSpaceIsValid) {
  const TruthSignal sig = Sines(0.01, 700, 300, 0.01, 1);
  for (const Family f : kAll) {
    const ParamSpace space(Spec(f, 12), sig);
    for (double u0 : {0.0, 0.5, 1.0}) {
      for (double u1 : {0.0, 0.37, 1.0}) {
        std::vector<double> u(space.axes().size(), u1);
        u[0] = u0;
        EXPECT_NO_THROW(space.At(u).Validate()) << estimator::ToString(f) << " " << u0 << " " << u1;
      }
    }
  }
}

TEST(Tune, ErrorCorrelationAndTotalVariationByHand) {
  // Error 0.5·truth: r² = 1; an error orthogonal to the truth: 0.
  EXPECT_NEAR(ErrorCorrelation(std::vector<double>{1, 2, 3, 4}, std::vector<double>{1.5, 3, 4.5, 6}),
              1.0, 1e-12);
  EXPECT_NEAR(ErrorCorrelation(std::vector<double>{1, -1, 1, -1}, std::vector<double>{2, 0, 0, -2}),
              0.0, 1e-12);
  // u = (0, 1, 2), e = (0, 0, 3): Σdu² = 2, Σde² = 6, Σdu·de = 3, r² = 9/12.
  EXPECT_NEAR(ErrorCorrelation(std::vector<double>{0, 1, 2}, std::vector<double>{0, 1, 5}), 0.75,
              1e-12);
  // A perfect estimate has no error variance: 0, not NaN.
  EXPECT_EQ(ErrorCorrelation(std::vector<double>{0, 1, 2}, std::vector<double>{0, 1, 2}), 0.0);
  // (|1| + |−2| + |3|) / 4.
  EXPECT_DOUBLE_EQ(TotalVariation(std::vector<double>{0, 1, -1, 2}), 1.5);
  EXPECT_THROW(TotalVariation(std::vector<double>{}), std::invalid_argument);
  EXPECT_THROW(ErrorCorrelation(std::vector<double>{1}, std::vector<double>{1}),
               std::invalid_argument);
}

// Least squares with M = j lags T/2 (Theorem 1): ScoreRun measures it, and the R² of an error
// that is mostly a delay is that of a phase-shifted copy, well above 0.
TEST(Tune, ScoreRunMeasuresTheDelayOfLeastSquares) {
  const TruthSignal sig = Sines(0.001, 1500, 300, 0.0, 1);
  estimator::DifferentiatorSpec spec;
  spec.family = Family::kLeastSquares;
  spec.deriv = 1;
  spec.order = 1;
  spec.n = 100;
  spec.ts_s = 0.001;
  const RunScore s = ScoreRun(spec, sig);
  EXPECT_NEAR(s.delay_s, 0.05, 0.002);
  EXPECT_GT(s.rmse, 0.0);
  EXPECT_GT(s.tv, 0.0);
  EXPECT_GE(s.r2, 0.0);
  EXPECT_LE(s.r2, 1.0);
  // M = j + 1 has no delay on a polynomial of degree j+1; on the sines the curvature of the
  // window leaves a few ms, far below T/2.
  spec.order = 2;
  EXPECT_LT(std::abs(ScoreRun(spec, sig).delay_s), 0.01);
}

TEST(Tune, BadSpecOrSignalIsRefused) {
  const TruthSignal sig = Sines(0.01, 700, 300, 0.01, 1);
  EXPECT_THROW(Tune(Spec(Family::kLeastSquares, 3), sig), std::invalid_argument);
  TruthSignal short_sig = sig;
  short_sig.first_scored = 690;
  EXPECT_THROW(Tune(Spec(Family::kLeastSquares, 10), short_sig), std::invalid_argument);
  TruthSignal ragged = sig;
  ragged.truth.pop_back();
  EXPECT_THROW(Tune(Spec(Family::kLeastSquares, 10), ragged), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::analysis

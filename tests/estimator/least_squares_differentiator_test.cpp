// The least-squares family behind the Differentiator interface: StreamingEstimator bit for bit.
#include "derivlab/estimator/least_squares_differentiator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace derivlab::estimator {
namespace {

constexpr double kTs = 0.001;

DifferentiatorSpec Ls(int deriv, int order, int n, EvalPoint at = EvalPoint::End()) {
  DifferentiatorSpec s;
  s.family = Family::kLeastSquares;
  s.deriv = deriv;
  s.order = order;
  s.n = n;
  s.ts_s = kTs;
  s.at = at;
  return s;
}

// Bitwise equality of two estimates (NaN equals NaN).
void ExpectSame(const Estimate& a, const Estimate& b, int step) {
  ASSERT_EQ(a.status, b.status) << step;
  EXPECT_EQ(a.order, b.order) << step;
  EXPECT_EQ(a.samples, b.samples) << step;
  EXPECT_EQ(a.t_s, b.t_s) << step;
  for (std::size_t k = 0; k < a.d.size(); ++k) {
    if (std::isnan(a.d[k])) {
      EXPECT_TRUE(std::isnan(b.d[k])) << step << " d" << k;
    } else {
      EXPECT_EQ(a.d[k], b.d[k]) << step << " d" << k;
    }
  }
}

TEST(LeastSquaresDifferentiator, SameEstimatesAsStreamingEstimatorBitForBit) {
  const DifferentiatorSpec spec = Ls(1, 2, 20);
  LeastSquaresDifferentiator d(spec);
  StreamingEstimator s(LeastSquaresDifferentiator::ToStreamConfig(spec));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  double t = 0.0;
  for (int i = 0; i < 400; ++i) {
    t += kTs;
    if (i == 150) t += 5 * kTs;                  // a gap
    if (i > 250 && i < 300) t += 0.2 * kTs * (i % 3);  // jitter
    double y = std::sin(3.0 * t) + noise(rng);
    if (i == 100) y = std::numeric_limits<double>::quiet_NaN();
    const double ti = (i == 200) ? t - 3 * kTs : t;  // out of order
    EXPECT_EQ(d.Push(ti, y), s.Push(ti, y)) << i;
    if (i == 320) {
      const DifferentiatorSpec longer = Ls(1, 1, 30);
      d.Reconfigure(longer);
      s.Reconfigure(LeastSquaresDifferentiator::ToStreamConfig(longer));
    }
    ExpectSame(d.Current(), s.Current(), i);
  }
  EXPECT_EQ(d.counters().accepted, s.counters().accepted);
  EXPECT_EQ(d.counters().rejected_non_finite, 1u);
  EXPECT_EQ(d.counters().rejected_out_of_order, 1u);
  EXPECT_EQ(d.counters().gaps, s.counters().gaps);
  EXPECT_EQ(d.counters().reconfigurations, 1u);
}

TEST(LeastSquaresDifferentiator, ImpulseResponseIsTheDesignNewestFirst) {
  for (EvalPoint at : {EvalPoint::End(), EvalPoint::Center()}) {
    const DifferentiatorSpec spec = Ls(1, 2, 12, at);
    const auto h = LeastSquaresDifferentiator(spec).ImpulseResponse();
    ASSERT_TRUE(h);
    const Design design({1, 2, 12, kTs, at});
    ASSERT_EQ(h->size(), design.weights().size());
    for (std::size_t k = 0; k < h->size(); ++k) {
      EXPECT_EQ((*h)[k], design.weights()[design.weights().size() - 1 - k]) << k;
    }
    EXPECT_EQ(LeastSquaresDifferentiator(spec).ImpulseResponse(5)->size(), 5u);
  }
}

TEST(LeastSquaresDifferentiator, RefusesABadSpecOrAnotherFamilyAndKeepsTheOld) {
  DifferentiatorSpec bad = Ls(2, 1, 10);
  EXPECT_THROW(LeastSquaresDifferentiator{bad}, std::invalid_argument);
  DifferentiatorSpec other = Ls(1, 1, 10);
  other.family = Family::kJacobi;
  EXPECT_THROW(LeastSquaresDifferentiator{other}, std::invalid_argument);
  LeastSquaresDifferentiator d(Ls(1, 1, 10));
  EXPECT_THROW(d.Reconfigure(bad), std::invalid_argument);
  EXPECT_THROW(d.Reconfigure(other), std::invalid_argument);
  EXPECT_EQ(d.spec().order, 1);
  EXPECT_EQ(d.spec().n, 10);
  for (int i = 0; i <= 10; ++i) d.Push(i * kTs, 2.0 * i * kTs);
  ASSERT_TRUE(d.Current().ready());
  EXPECT_NEAR(d.Current().d[1], 2.0, 1e-9);
  EXPECT_EQ(MakeLeastSquares(Ls(1, 1, 10))->spec().family, Family::kLeastSquares);
}

}  // namespace
}  // namespace derivlab::estimator

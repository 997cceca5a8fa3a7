// Designs sharing one window's moments against a StreamingEstimator of each design alone.
#include "derivlab/estimator/shared_window.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace derivlab::estimator {
namespace {

constexpr double kTs = 0.001;

struct Design_ {
  int order;
  EvalPoint at;
};

// A stream with what a sensor delivers now and then: jitter, a gap, a NaN, a duplicate.
std::vector<std::pair<double, double>> Samples(int count) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<std::pair<double, double>> s;
  double t = 0.0;
  for (int i = 0; i < count; ++i) {
    t += kTs;
    if (i == 700) t += 7 * kTs;                        // a gap
    if (i > 1200 && i < 1260) t += 1e-5 * (i % 3);     // jitter: non-uniform windows
    double y = 5.0 + std::sin(9.0 * t) + noise(rng);
    if (i == 900) y = std::numeric_limits<double>::quiet_NaN();
    s.emplace_back(t, y);
    if (i == 1000) s.emplace_back(t, y);                // a duplicate
  }
  return s;
}

void ExpectSame(const Estimate& a, const Estimate& b, int i, int member) {
  ASSERT_EQ(a.status, b.status) << i << " member " << member;
  ASSERT_EQ(a.why, b.why) << i;
  ASSERT_EQ(a.order, b.order) << i;
  ASSERT_EQ(a.samples, b.samples) << i;
  ASSERT_EQ(std::memcmp(&a.t_s, &b.t_s, sizeof a.t_s), 0) << i;
  ASSERT_EQ(std::memcmp(&a.newest_t_s, &b.newest_t_s, sizeof a.newest_t_s), 0) << i;
  for (int k = 0; k <= a.order; ++k) {
    ASSERT_EQ(std::memcmp(&a.d[k], &b.d[k], sizeof(double)), 0)
        << "sample " << i << " member " << member << " d" << k << ": " << a.d[k] << " vs " << b.d[k];
  }
}

TEST(SharedWindow, EveryMemberEqualsItsOwnStreamBitForBit) {
  for (int n : {6, 50, 251}) {
    const std::vector<Design_> designs = {
        {1, EvalPoint::End()}, {2, EvalPoint::End()}, {3, EvalPoint::Center()},
        {0, EvalPoint::End()}, {6, EvalPoint::At(0.3 * n * kTs)}, {2, EvalPoint::Center()},
        {1, EvalPoint::End()}, {4, EvalPoint::End()}};
    SharedWindow shared(n, kTs);
    std::vector<StreamingEstimator> alone;
    for (const auto& d : designs) {
      EXPECT_EQ(shared.Add(d.order, d.at), static_cast<int>(alone.size()));
      StreamConfig c;
      c.order = d.order;
      c.n = n;
      c.ts_s = kTs;
      c.at = d.at;
      alone.emplace_back(c);
    }
    shared.Remove(5);  // a member that leaves is no longer computed; the others are unchanged
    int i = 0;
    for (const auto& [t, y] : Samples(3000)) {
      const Refusal r = shared.Push(t, y);
      for (std::size_t m = 0; m < alone.size(); ++m) {
        ASSERT_EQ(alone[m].Push(t, y), r) << i;
        if (r != Refusal::kNone || m == 5) continue;
        ExpectSame(shared.Current(static_cast<int>(m)), alone[m].Current(), i, static_cast<int>(m));
      }
      ++i;
    }
  }
}

TEST(SharedWindow, MembersJoinOnlyBeforeTheFirstPushAndMustBeValid) {
  SharedWindow shared(20, kTs);
  EXPECT_THROW(shared.Add(1, EvalPoint::At(1.0)), std::invalid_argument);  // outside the window
  EXPECT_THROW(shared.Add(kMaxOrder + 1, EvalPoint::End()), std::invalid_argument);
  EXPECT_EQ(shared.Add(2, EvalPoint::End()), 0);
  EXPECT_FALSE(shared.started());
  shared.Push(0.0, 1.0);
  EXPECT_TRUE(shared.started());
  EXPECT_EQ(shared.Current(0).status, EstimateStatus::kNotReady);
  EXPECT_THROW(shared.Add(1, EvalPoint::End()), std::logic_error);
  EXPECT_THROW(SharedWindow(0, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::estimator

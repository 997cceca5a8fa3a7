// The streaming estimator: readiness, bad samples, gaps, hot swap, and agreement with the FIR.
#include "derivlab/estimator/streaming.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <random>
#include <stdexcept>
#include <vector>

namespace derivlab::estimator {
namespace {

constexpr double kTs = 0.001;

double Signal(double t) { return 3.0 + std::sin(7.0 * t) + 0.4 * std::cos(23.0 * t); }

StreamConfig Config(int order, int n, EvalPoint at = EvalPoint::End()) {
  StreamConfig c;
  c.order = order;
  c.n = n;
  c.ts_s = kTs;
  c.at = at;
  return c;
}

// The direct FIR on the last n+1 samples, for every derivative 0..M.
std::vector<double> DirectFir(const std::deque<double>& window, int order, int n, EvalPoint at) {
  std::vector<double> out;
  std::vector<double> w(window.begin(), window.end());
  for (int k = 0; k <= order; ++k) out.push_back(Design({k, order, n, kTs, at}).Apply(w));
  return out;
}

TEST(Streaming, NotReadyUntilTheWindowIsFull) {
  StreamingEstimator s(Config(2, 10));
  for (int i = 0; i < 10; ++i) {
    EXPECT_FALSE(s.Update(i * kTs, Signal(i * kTs)).ready()) << i;
  }
  const Estimate& e = s.Update(10 * kTs, Signal(10 * kTs));
  EXPECT_EQ(e.status, EstimateStatus::kReady);
  EXPECT_EQ(e.samples, 11);
  EXPECT_DOUBLE_EQ(e.newest_t_s, 10 * kTs);
}

TEST(Streaming, AgreesWithTheDirectFirOverALongRun) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int order = 0; order <= 4; ++order) {
    for (int n : {order + 1, 50, 250}) {
      for (EvalPoint at : {EvalPoint::End(), EvalPoint::Center()}) {
        StreamingEstimator s(Config(order, n, at));
        std::deque<double> window;
        double worst = 0.0;
        const int steps = 20000;
        for (int i = 0; i < steps; ++i) {
          const double t = i * kTs;
          const double y = Signal(t) + noise(rng);
          window.push_back(y);
          if (window.size() > static_cast<std::size_t>(n + 1)) window.pop_front();
          const Estimate& e = s.Update(t, y);
          if (window.size() < static_cast<std::size_t>(n + 1)) continue;
          ASSERT_EQ(e.status, EstimateStatus::kReady);
          if (i % 97 != 0 && i < steps - 3) continue;
          const auto fir = DirectFir(window, order, n, at);
          for (int k = 0; k <= order; ++k) {
            // Relative to the FIR's own rounding scale Σ|h_i y_i|.
            const Design d({k, order, n, kTs, at});
            double scale = 0.0;
            for (int q = 0; q <= n; ++q) scale += std::abs(d.weights()[q] * window[q]);
            worst = std::max(worst, std::abs(e.d[k] - fir[k]) / scale);
          }
        }
        EXPECT_LT(worst, 1e-10) << "M=" << order << " n=" << n;
      }
    }
  }
}

TEST(Streaming, RejectsAndCountsBadSamplesAndKeepsGoing) {
  StreamingEstimator clean(Config(2, 20));
  StreamingEstimator dirty(Config(2, 20));
  for (int i = 0; i < 200; ++i) {
    const double t = i * kTs;
    clean.Update(t, Signal(t));
    Refusal st = Refusal::kOutOfOrder;
    dirty.Update(t, Signal(t), &st);
    EXPECT_EQ(st, Refusal::kNone);
    if (i == 50) {
      EXPECT_EQ(dirty.Push(t + 0.5 * kTs, std::nan("")), Refusal::kNonFinite);
      EXPECT_EQ(dirty.Push(t + 0.5 * kTs, INFINITY), Refusal::kNonFinite);
      EXPECT_EQ(dirty.Push(std::nan(""), 1.0), Refusal::kNonFinite);
    }
    if (i == 80) {
      EXPECT_EQ(dirty.Push(t, 99.0), Refusal::kDuplicate);
    }
    if (i == 120) {
      EXPECT_EQ(dirty.Push(t - 5 * kTs, 99.0), Refusal::kOutOfOrder);
    }
    const Estimate& a = clean.Current();
    const Estimate& b = dirty.Current();
    ASSERT_EQ(a.status, b.status) << i;
    if (a.ready()) {
      for (int k = 0; k <= 2; ++k) EXPECT_NEAR(a.d[k], b.d[k], 1e-9 * (1 + std::abs(a.d[k])));
    }
  }
  EXPECT_EQ(dirty.counters().rejected_non_finite, 3u);
  EXPECT_EQ(dirty.counters().rejected_duplicate, 1u);
  EXPECT_EQ(dirty.counters().rejected_out_of_order, 1u);
  EXPECT_EQ(dirty.counters().rejected(), 5u);
  EXPECT_EQ(dirty.counters().accepted, 200u);
}

// A missing sample: the estimate is flagged and fitted on the actual timestamps, so a
// polynomial the fit can represent is still differentiated exactly. Pretending the grid were
// uniform would be off by a whole sample's worth of the derivative.
TEST(Streaming, GapIsFittedOnActualTimestampsAndFlaggedDegraded) {
  auto x = [](double t) { return 1.0 + 2.0 * t - 30.0 * t * t; };
  auto dx = [](double t) { return 2.0 - 60.0 * t; };
  StreamingEstimator s(Config(2, 20));
  int degraded = 0;
  for (int i = 0; i < 100; ++i) {
    if (i == 40 || i == 41 || i == 42) continue;  // three samples lost
    const double t = i * kTs;
    const Estimate& e = s.Update(t, x(t));
    if (i < 20) continue;
    ASSERT_TRUE(e.ready()) << i;
    EXPECT_NEAR(e.d[1], dx(t), 1e-8) << i;
    const bool gap_in_window = i >= 43 && i <= 42 + 20;
    EXPECT_EQ(e.status, gap_in_window ? EstimateStatus::kDegraded : EstimateStatus::kReady) << i;
    degraded += e.status == EstimateStatus::kDegraded;
  }
  EXPECT_EQ(s.counters().gaps, 1u);
  EXPECT_EQ(degraded, 20);
  EXPECT_EQ(s.counters().degraded_estimates, 20u);
}

TEST(Streaming, JitteredTimestampsUseTheExactNonUniformFit) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  auto x = [](double t) { return 4.0 * t * t * t - t; };
  auto dx = [](double t) { return 12.0 * t * t - 1.0; };
  StreamingEstimator s(Config(3, 30));
  for (int i = 0; i < 200; ++i) {
    const double t = (i + jitter(rng)) * kTs;
    const Estimate& e = s.Update(t, x(t));
    if (i > 35) {
      ASSERT_EQ(e.status, EstimateStatus::kReady) << i;
      EXPECT_NEAR(e.d[1], dx(t), 1e-8);
    }
  }
}

TEST(Streaming, AfterALongGapItIsNotReadyThenDegradedThenReady) {
  StreamingEstimator s(Config(1, 10));
  for (int i = 0; i < 30; ++i) s.Update(i * kTs, Signal(i * kTs));
  EXPECT_EQ(s.Current().status, EstimateStatus::kReady);
  const double t0 = 1.0;  // a gap far longer than the window
  EXPECT_EQ(s.Update(t0, Signal(t0)).status, EstimateStatus::kNotReady);
  EXPECT_EQ(s.Update(t0 + kTs, Signal(t0 + kTs)).status, EstimateStatus::kDegraded);
  for (int i = 2; i <= 10; ++i) s.Update(t0 + i * kTs, Signal(t0 + i * kTs));
  EXPECT_EQ(s.Current().status, EstimateStatus::kReady);
}

// Samples closer together than Ts (twice as dense, or irregular and denser): a window of n·Ts
// holds more than n+1 samples, and the history must grow to span it. Until it does, the
// estimate says why it is not ready.
TEST(Streaming, SamplesDenserThanTsStillFillTheWindow) {
  auto x = [](double t) { return 1.0 + 2.0 * t - 30.0 * t * t; };
  auto dx = [](double t) { return 2.0 - 60.0 * t; };
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> spacing(0.1, 0.9);  // in units of Ts
  for (const bool irregular : {false, true}) {
    StreamingEstimator s(Config(2, 20));
    double t = 0.0;
    int ready = 0;
    for (int i = 0; i < 400; ++i) {
      t += (irregular ? spacing(rng) : 0.5) * kTs;
      const Estimate& e = s.Update(t, x(t));
      if (t < 20 * kTs - 1e-12) {
        EXPECT_EQ(e.status, EstimateStatus::kNotReady) << i;
        EXPECT_EQ(e.why, NotReady::kFilling) << i;
        continue;
      }
      if (t < 21 * kTs) continue;  // the window reaches the first sample about now
      ASSERT_EQ(e.status, EstimateStatus::kReady) << "irregular " << irregular << " i " << i;
      EXPECT_EQ(e.why, NotReady::kNone);
      EXPECT_GT(e.samples, 21);  // more than n+1 samples in the window
      EXPECT_NEAR(e.d[1], dx(t), 1e-8) << i;
      ++ready;
    }
    EXPECT_GT(ready, 200) << "irregular " << irregular;
  }
}

// A stream so dense that the window would need more samples than the history may hold is not
// ready, and says so, instead of growing without bound.
TEST(Streaming, TooDenseForTheHistoryLimitSaysWhy) {
  StreamConfig c = Config(1, 10);
  c.max_samples_held = 64;
  StreamingEstimator s(c);
  for (int i = 0; i < 500; ++i) s.Update(i * 0.1 * kTs, 1.0);  // 101 samples per window
  EXPECT_EQ(s.Current().status, EstimateStatus::kNotReady);
  EXPECT_EQ(s.Current().why, NotReady::kTooDense);
  EXPECT_STREQ(ToString(NotReady::kTooDense), "too-dense");
  StreamConfig bad = Config(1, 10);
  bad.max_samples_held = 0;
  EXPECT_THROW(StreamingEstimator{bad}, std::invalid_argument);
}

TEST(Streaming, NotReadyAtStartUpSaysItIsFilling) {
  StreamingEstimator s(Config(1, 10));
  EXPECT_EQ(s.Current().why, NotReady::kFilling);
  EXPECT_EQ(s.Update(0.0, 1.0).why, NotReady::kFilling);
  for (int i = 1; i <= 10; ++i) s.Update(i * kTs, 1.0);
  EXPECT_EQ(s.Current().why, NotReady::kNone);
  EXPECT_STREQ(ToString(NotReady::kFilling), "filling");
}

// Hot swap: change order and window between two samples; the output has no gap and equals the
// new design's FIR from the first sample after the change.
TEST(Streaming, DesignChangeMidStreamHasNoGap) {
  StreamConfig c = Config(1, 50);
  c.history_samples = 400;
  StreamingEstimator s(c);
  std::deque<double> history;
  for (int i = 0; i < 3000; ++i) {
    const double t = i * kTs;
    const double y = Signal(t);
    history.push_back(y);
    if (history.size() > 1000) history.pop_front();
    if (i == 1000) {
      StreamConfig next = Config(2, 200, EvalPoint::End());
      next.history_samples = 400;
      s.Reconfigure(next);
      EXPECT_EQ(s.Current().order, 2);  // the current sample already uses the new design
    }
    if (i == 2000) {
      StreamConfig back = Config(1, 50, EvalPoint::Center());
      s.Reconfigure(back);
    }
    const Estimate& e = s.Update(t, y);
    if (i < 50) continue;
    ASSERT_EQ(e.status, EstimateStatus::kReady) << i;
    const int n = s.config().n;
    std::deque<double> window(history.end() - (n + 1), history.end());
    const auto fir = DirectFir(window, s.config().order, n, s.config().at);
    EXPECT_NEAR(e.d[1], fir[1], 1e-9 * (1 + std::abs(fir[1]))) << i;
  }
  EXPECT_EQ(s.counters().reconfigurations, 2u);
}

TEST(Streaming, SwapToALongerWindowThanTheHistoryStaysContinuousButDegraded) {
  StreamingEstimator s(Config(1, 20));  // keeps only 21 (+1) samples
  for (int i = 0; i < 100; ++i) s.Update(i * kTs, Signal(i * kTs));
  s.Reconfigure(Config(1, 60));
  const Estimate& e = s.Update(100 * kTs, Signal(100 * kTs));
  EXPECT_EQ(e.status, EstimateStatus::kDegraded);
  for (int i = 101; i <= 160; ++i) s.Update(i * kTs, Signal(i * kTs));
  EXPECT_EQ(s.Current().status, EstimateStatus::kReady);
}

TEST(Streaming, RefusesABadReconfigurationAndKeepsTheOldOne) {
  StreamingEstimator s(Config(2, 20));
  StreamConfig bad = Config(2, 1);
  EXPECT_THROW(s.Reconfigure(bad), std::invalid_argument);
  EXPECT_EQ(s.config().n, 20);
  StreamConfig neg = Config(-1, 20);
  EXPECT_THROW(StreamingEstimator{neg}, std::invalid_argument);
}

TEST(Batch, OfflineRemovesTheDelay) {
  // Degree j+1 = 2 signal, M = j = 1: causal lags by T/2, offline does not.
  const int n = 40;
  std::vector<double> t, y;
  for (int i = 0; i < 400; ++i) {
    t.push_back(i * kTs);
    y.push_back(5.0 * t.back() * t.back());
  }
  StreamConfig c = Config(1, n);
  const BatchResult causal = EstimateBatch(t, y, c, 1, BatchMode::kCausal);
  const BatchResult offline = EstimateBatch(t, y, c, 1, BatchMode::kOffline);
  for (int i = 0; i < 400; ++i) {
    if (i < n) {
      EXPECT_TRUE(std::isnan(causal.value[i]));
    } else {
      EXPECT_NEAR(causal.value[i], 10.0 * (t[i] - n * kTs / 2), 1e-8);
    }
    if (i >= n / 2 && i < 400 - n / 2) {
      EXPECT_NEAR(offline.value[i], 10.0 * t[i], 1e-8) << i;
      EXPECT_DOUBLE_EQ(offline.t_s[i], t[i]);
    } else {
      EXPECT_TRUE(std::isnan(offline.value[i])) << i;
    }
  }
  const Design d({1, 1, n, kTs});
  const auto fir = FilterUniform(d, y);
  for (int i = n; i < 400; ++i) EXPECT_NEAR(fir[i], causal.value[i], 1e-8);
  EXPECT_THROW(EstimateBatch(t, std::vector<double>(3), c, 1, BatchMode::kCausal),
               std::invalid_argument);
}

TEST(Batch, BadSamplesAreMarkedNotReady) {
  std::vector<double> t{0, 0.001, 0.002, 0.002, 0.003, 0.001, 0.004, 0.005};
  std::vector<double> y{0, 1, 2, 9, std::nan(""), 9, 4, 5};
  const BatchResult r = EstimateBatch(t, y, Config(1, 2), 1, BatchMode::kCausal);
  EXPECT_TRUE(std::isnan(r.value[3]));  // duplicate
  EXPECT_TRUE(std::isnan(r.value[4]));  // NaN
  EXPECT_TRUE(std::isnan(r.value[5]));  // out of order
  EXPECT_EQ(r.status[3], EstimateStatus::kNotReady);
  EXPECT_NEAR(r.value[2], 1000.0, 1e-9);
  // 0.003 was lost: the window at 0.004 has a gap and is fitted on the actual times.
  EXPECT_EQ(r.status[6], EstimateStatus::kDegraded);
  EXPECT_NEAR(r.value[6], 1000.0, 1e-9);
}

// All derivatives d0..dM at once, and why each entry without an estimate has none.
TEST(Batch, AllDerivativesAndWhyNotReady) {
  auto x = [](double t) { return 1.0 + 2.0 * t - 30.0 * t * t; };
  std::vector<double> t, y;
  for (int i = 0; i < 60; ++i) {
    t.push_back(i * kTs);
    y.push_back(x(i * kTs));
  }
  t[30] = t[29];  // a duplicate: refused, with no NotReady reason of its own
  const int n = 10;
  for (const BatchMode mode : {BatchMode::kCausal, BatchMode::kOffline}) {
    const BatchResult r = EstimateBatch(t, y, Config(2, n), 1, mode, true);
    ASSERT_EQ(r.order, 2);
    ASSERT_EQ(r.all.size(), 3 * t.size());
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (r.status[k] == EstimateStatus::kNotReady) {
        EXPECT_TRUE(std::isnan(r.all[3 * k + 1])) << k;
        continue;
      }
      EXPECT_EQ(r.why[k], NotReady::kNone);
      const double te = r.t_s[k];
      EXPECT_NEAR(r.all[3 * k + 0], x(te), 1e-9) << k;
      EXPECT_NEAR(r.all[3 * k + 1], 2.0 - 60.0 * te, 1e-7) << k;
      EXPECT_NEAR(r.all[3 * k + 2], -60.0, 1e-3) << k;
      EXPECT_EQ(r.all[3 * k + 1], r.value[k]);
    }
    EXPECT_EQ(r.why[30], NotReady::kNone);
    EXPECT_EQ(r.status[30], EstimateStatus::kNotReady);
    if (mode == BatchMode::kCausal) {
      EXPECT_EQ(r.why[0], NotReady::kFilling);
      EXPECT_EQ(r.why[n - 1], NotReady::kFilling);
      EXPECT_EQ(r.status[n], EstimateStatus::kReady);
    } else {
      EXPECT_EQ(r.why[59], NotReady::kPastTheEnd);
      EXPECT_EQ(r.why[0], NotReady::kFilling);  // the window centred on it starts before t = 0
    }
  }
  EXPECT_TRUE(EstimateBatch(t, y, Config(2, n), 1, BatchMode::kCausal).all.empty());
}

// PushMany is Push then Current for every sample, bit for bit: through the uniform steady
// state (its fast path), the resynchronisations, a gap, jitter, refused samples (NaN,
// duplicate, older) and samples denser than Ts that make the ring grow, for every order.
TEST(Streaming, PushManyEqualsPushThenCurrentBitForBit) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> t, y;
  double now = 3.0;
  auto add = [&](double dt, double value) {
    now += dt;
    t.push_back(now);
    y.push_back(value);
  };
  for (int k = 0; k < 700; ++k) add(1e-3, std::sin(now) + noise(rng));     // uniform
  add(5e-3, 0.2);                                                            // a gap
  for (int k = 0; k < 300; ++k) add(1e-3 * (1.0 + 0.2 * noise(rng)), std::cos(now));  // jitter
  y.push_back(NAN), t.push_back(now + 1e-3);                                 // not finite
  t.push_back(now), y.push_back(1.0);                                        // duplicate
  t.push_back(now - 1e-3), y.push_back(1.0);                                 // older
  for (int k = 0; k < 400; ++k) add(1e-3, 0.5 * now * now + noise(rng));    // uniform again
  for (int k = 0; k < 600; ++k) add(2.5e-4, now + noise(rng));              // denser than Ts
  for (int k = 0; k < 900; ++k) add(1e-3, std::exp(-now) + noise(rng));     // uniform again

  for (int order = 0; order <= kMaxOrder; ++order) {
    StreamConfig config;
    config.order = order;
    config.n = 40 + 10 * order;
    config.ts_s = 1e-3;
    StreamingEstimator one(config), many(config);
    const std::size_t count = t.size(), width = static_cast<std::size_t>(order) + 1;
    std::vector<double> d(count * width), t_eval(count);
    std::vector<Refusal> refusal(count);
    std::vector<EstimateStatus> status(count);
    // Two calls, so that the second starts in the middle of a stream.
    const std::size_t split = 333;
    for (std::size_t begin : {std::size_t{0}, split}) {
      const std::size_t end = begin == 0 ? split : count;
      many.PushMany({t.data() + begin, end - begin}, {y.data() + begin, end - begin},
                    {.d = d.data() + begin * width, .stride = width, .first = 0, .last = order,
                     .t_eval = t_eval.data() + begin, .refusal = refusal.data() + begin,
                     .status = status.data() + begin});
    }
    std::size_t ready = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const Refusal r = one.Push(t[i], y[i]);
      const Estimate& e = one.Current();
      ASSERT_EQ(refusal[i], r) << "order " << order << " sample " << i;
      ASSERT_EQ(status[i], e.status) << "order " << order << " sample " << i;
      const bool ok = r == Refusal::kNone && e.ready();
      ready += ok;
      for (int k = 0; k <= order; ++k) {
        const double want = ok ? e.d[k] : NAN;
        const double got = d[i * width + static_cast<std::size_t>(k)];
        // Bit for bit (NaN where no estimate exists).
        ASSERT_TRUE(std::isnan(want) ? std::isnan(got) : got == want)
            << "order " << order << " sample " << i << " d" << k << ": " << got << " vs " << want;
      }
      ASSERT_TRUE(ok ? t_eval[i] == e.t_s : std::isnan(t_eval[i])) << "sample " << i;
    }
    EXPECT_GT(ready, count / 2) << "order " << order;
    EXPECT_EQ(many.counters().accepted, one.counters().accepted);
    EXPECT_EQ(many.counters().rejected(), one.counters().rejected());
    EXPECT_EQ(many.counters().gaps, one.counters().gaps);
    EXPECT_EQ(many.counters().degraded_estimates, one.counters().degraded_estimates);
    // The state after PushMany is the state after the loop: the next estimate agrees too.
    ASSERT_EQ(many.Push(now + 1e-3, 0.25), one.Push(now + 1e-3, 0.25));
    for (int k = 0; k <= order; ++k) EXPECT_EQ(many.Current().d[k], one.Current().d[k]);
  }
}

TEST(Streaming, PushManyWritesOnlyTheDerivativesAskedFor) {
  StreamConfig config;
  config.order = 3;
  config.n = 30;
  StreamingEstimator one(config), many(config);
  std::vector<double> t(200), y(200), d1(200);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = 1e-3 * static_cast<double>(i);
    y[i] = std::sin(5.0 * t[i]);
  }
  many.PushMany(t, y, {.d = d1.data(), .stride = 1, .first = 1, .last = 1});
  for (std::size_t i = 0; i < t.size(); ++i) {
    const Estimate& e = one.Update(t[i], y[i]);
    EXPECT_TRUE(e.ready() ? d1[i] == e.d[1] : std::isnan(d1[i])) << i;
  }
  EXPECT_THROW(many.PushMany(t, y, {.d = d1.data(), .first = 2, .last = 4}),
               std::invalid_argument);
  EXPECT_THROW(many.PushMany(t, {y.data(), 10}, {}), std::invalid_argument);
  EXPECT_THROW(many.PushMany(t, y, {.first = 7, .last = 7}), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::estimator

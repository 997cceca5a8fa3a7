// The estimate of a recorded signal: bad rows counted by reason, marked and never used; causal
// vs offline placement; non-uniform timestamps fitted on the actual times; the output CSV.
#include "derivlab/analysis/estimate_signal.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace derivlab::analysis {
namespace {

using estimator::EstimateStatus;
using estimator::Refusal;

CsvColumns Read(const std::string& text) {
  std::istringstream in(text);
  return ReadCsvColumns(in, "rec.csv", {"t", "y"});
}

// x(t) = 2 + 3t − 4t² at `rows` samples, spacing 1 ms, or jittered 0.6..1.4 ms.
std::string Quadratic(int rows, bool jitter) {
  std::string s = "t,y\n";
  double t = 0.0;
  for (int i = 0; i < rows; ++i) {
    t = jitter ? t + 0.001 * (1.0 + 0.4 * std::sin(1.7 * i) * std::sin(0.31 * i)) : i * 0.001;
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", t, 2 + 3 * t - 4 * t * t);
    s += buf;
  }
  return s;
}

SignalSpec Spec(int deriv, int order, int n, estimator::BatchMode mode) {
  SignalSpec spec;
  spec.config.order = order;
  spec.config.n = n;
  spec.config.ts_s = 0.001;
  spec.deriv = deriv;
  spec.mode = mode;
  return spec;
}

TEST(EstimateSignal, BadRowsAreCountedByReasonMarkedAndNeverUsed) {
  // Lines: 1 header, 2..: rows. A NaN, an empty value, an infinity, a duplicate time and an
  // older time; none may enter the fit (y = 1000 on them would spoil the slope 5).
  std::string text = "t,y\n";
  for (int i = 0; i < 40; ++i) {
    const double t = i * 0.001;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", t, 5 * t);
    text += buf;
    if (i == 10) text += "0.0105,nan\n";  // line 13
    if (i == 12) text += "0.0125,\n";     // line 16
    if (i == 14) text += "inf,1000\n";    // line 19
    if (i == 20) text += "0.02,1000\n";   // line 26: duplicate of line 25
    if (i == 30) text += "0.0295,1000\n"; // line 37: older than line 36
  }
  SignalRows rows = SortSignalRows(Read(text), "t", "y");
  ASSERT_EQ(rows.rows(), 45u);
  EXPECT_EQ(rows.used_t_s.size(), 40u);
  EXPECT_EQ(rows.rejected(), 5u);
  EXPECT_EQ(rows.rejected_lines[Refusal::kNonFinite], (std::vector<std::size_t>{13, 16, 19}));
  EXPECT_EQ(rows.rejected_lines[Refusal::kDuplicate], (std::vector<std::size_t>{26}));
  EXPECT_EQ(rows.rejected_lines[Refusal::kOutOfOrder], (std::vector<std::size_t>{37}));
  EXPECT_EQ(rows.fate[11], Refusal::kNonFinite);  // line 13
  EXPECT_EQ(rows.fate[24], Refusal::kDuplicate);  // line 26

  const SignalEstimate e = EstimateSignal(std::move(rows), Spec(1, 1, 5, estimator::BatchMode::kCausal));
  ASSERT_EQ(e.used.status.size(), 40u);
  EXPECT_EQ(e.ready + e.degraded + e.not_ready, 40u);
  EXPECT_GT(e.estimated(), 30u);
  for (std::size_t k = 0; k < e.used.status.size(); ++k) {
    if (e.used.status[k] == EstimateStatus::kNotReady) continue;
    EXPECT_NEAR(e.used.value[k], 5.0, 1e-6) << "used row " << k;
  }

  std::ostringstream out;
  WriteSignalEstimateCsv(out, e, "t", "y");
  std::istringstream lines(out.str());
  std::string line;
  std::vector<std::string> all;
  while (std::getline(lines, line)) all.push_back(line);
  ASSERT_EQ(all.size(), 46u);  // header + one line per input row
  EXPECT_EQ(all[0], "t,y,t_eval,d1,status");
  EXPECT_EQ(all[12], "0.0105,,,,rejected-not-finite");
  EXPECT_EQ(all[18], "inf,1000,,,rejected-not-finite");
  EXPECT_EQ(all[25], "0.02,1000,,,rejected-duplicate-time");
  EXPECT_EQ(all[36], "0.0295,1000,,,rejected-out-of-order");
  EXPECT_EQ(all[1], "0,0,,,not-ready");
}

TEST(EstimateSignal, TooFewUsableRowsIsAnErrorNamingSourceAndColumns) {
  try {
    SortSignalRows(Read("t,y\n0,1\nnan,2\n0,3\n"), "t", "y");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "rec.csv: only 1 usable rows of (t, y)");
  }
}

TEST(EstimateSignal, CausalLagsByHalfTheWindowOfflineDoesNot) {
  // M = j = 1, n = 20 (T = 20 ms): the causal slope is the true slope T/2 before the newest
  // sample (Theorem 1); offline the window is centred on each sample.
  const CsvColumns csv = Read(Quadratic(200, false));
  const SignalEstimate c =
      EstimateSignal(SortSignalRows(csv, "t", "y"), Spec(1, 1, 20, estimator::BatchMode::kCausal));
  const SignalEstimate o =
      EstimateSignal(SortSignalRows(csv, "t", "y"), Spec(1, 1, 20, estimator::BatchMode::kOffline));
  EXPECT_EQ(c.ready, 180u);
  EXPECT_EQ(o.ready, 180u);
  EXPECT_EQ(c.not_ready, 20u);
  for (std::size_t k = 0; k < 200; ++k) {
    const double t = k * 0.001;
    if (c.used.status[k] == EstimateStatus::kReady) {
      EXPECT_NEAR(c.used.value[k], 3 - 8 * (t - 0.01), 1e-6) << k;
    }
    if (o.used.status[k] == EstimateStatus::kReady) {
      EXPECT_NEAR(o.used.t_s[k], t, 1e-12) << k;
      EXPECT_NEAR(o.used.value[k], 3 - 8 * t, 1e-6) << k;
    }
  }
  EXPECT_EQ(o.used.status.front(), EstimateStatus::kNotReady);
  EXPECT_EQ(o.used.status.back(), EstimateStatus::kNotReady);  // no window centred on it
}

TEST(EstimateSignal, NonUniformTimestampsAreFittedExactly) {
  // An order-2 fit on the actual (jittered) times reproduces the quadratic's slope exactly.
  const SignalEstimate e = EstimateSignal(SortSignalRows(Read(Quadratic(300, true)), "t", "y"),
                                          Spec(1, 2, 20, estimator::BatchMode::kCausal));
  EXPECT_GT(e.estimated(), 250u);
  for (std::size_t k = 0; k < e.used.status.size(); ++k) {
    if (e.used.status[k] == EstimateStatus::kNotReady) continue;
    EXPECT_DOUBLE_EQ(e.used.t_s[k], e.rows.used_t_s[k]);  // --at end: the newest sample
    EXPECT_NEAR(e.used.value[k], 3 - 8 * e.used.t_s[k], 1e-6) << k;
  }
}

TEST(EstimateSignal, MedianSpacingIgnoresOneGap) {
  EXPECT_NEAR(MedianSpacing({0.0, 0.001, 0.002, 0.010, 0.011}), 0.001, 1e-15);
  EXPECT_THROW(MedianSpacing({0.0}), std::invalid_argument);
}

TEST(EstimateSignal, RowEstimatesGiveOneOutcomePerInputRow) {
  // Rows: 10 good ones with y = 5t, a NaN value, a duplicate time, then 10 more good ones.
  std::string text = "t,y\n";
  for (int i = 0; i < 20; ++i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", i * 0.001, 5 * i * 0.001);
    text += buf;
    if (i == 9) {
      std::snprintf(buf, sizeof buf, "0.0095,nan\n%.17g,1000\n", i * 0.001);  // NaN, same time
      text += buf;
    }
  }
  const SignalEstimate e = EstimateSignal(SortSignalRows(Read(text), "t", "y"),
                                          Spec(1, 1, 4, estimator::BatchMode::kCausal));
  const std::vector<RowEstimate> rows = RowEstimates(e);
  ASSERT_EQ(rows.size(), 22u);
  for (std::size_t r = 0; r < 4; ++r) {
    EXPECT_STREQ(rows[r].status, "not-ready") << r;
    EXPECT_TRUE(std::isnan(rows[r].value) && std::isnan(rows[r].t_eval_s)) << r;
  }
  EXPECT_STREQ(rows[10].status, "rejected-not-finite");
  EXPECT_STREQ(rows[11].status, "rejected-duplicate-time");
  EXPECT_TRUE(std::isnan(rows[10].value) && std::isnan(rows[11].t_eval_s));
  for (std::size_t r : {4u, 9u, 12u, 21u}) {
    EXPECT_STREQ(rows[r].status, "ready") << r;
    EXPECT_NEAR(rows[r].value, 5.0, 1e-9) << r;
    EXPECT_DOUBLE_EQ(rows[r].t_eval_s, e.rows.t_s[r]) << r;  // at the newest sample
  }
}

TEST(EstimateSignal, SamplesOnSpacingAcceptsOnlyAWholeNumberOfSpacings) {
  EXPECT_EQ(SamplesOnSpacing(0.05, 0.001), 50);
  EXPECT_EQ(SamplesOnSpacing(0.05, 0.001 * (1 + 5e-4)), 50);  // within 1e-3 of 50
  EXPECT_EQ(SamplesOnSpacing(0.0505, 0.001), std::nullopt);    // 50.5
  EXPECT_EQ(SamplesOnSpacing(0.0004, 0.001), std::nullopt);    // below one spacing
  EXPECT_EQ(SamplesOnSpacing(0.05, 0.0), std::nullopt);        // infinite ratio
}

// What the output CSV says reads back exactly: epoch timestamps keep their microseconds, the
// estimates are the same doubles, and with `all` every derivative d0..dM has its column; the
// file reads back with the same reader, quoted names and another delimiter included.
TEST(EstimateSignal, OutputCsvReadsBackExactlyWithAllDerivatives) {
  std::string text = "t;\"pos; m\"\n";
  for (int i = 0; i < 30; ++i) {
    const double t = 1735689600.123456 + i * 0.001;
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.17g;%.17g\n", t, 0.5 * i - 0.01 * i * i);
    text += buf;
  }
  std::istringstream in(text);
  const CsvColumns csv = ReadCsvColumns(in, "rec.csv", {"t", "pos; m"}, ';');
  SignalSpec spec = Spec(1, 2, 10, estimator::BatchMode::kCausal);
  spec.all = true;
  const SignalEstimate e = EstimateSignal(SortSignalRows(csv, "t", "pos; m"), spec);
  EXPECT_EQ(e.not_ready, 10u);
  EXPECT_EQ(e.not_ready_why.at(estimator::NotReady::kFilling), 10u);

  std::ostringstream out;
  WriteSignalEstimateCsv(out, e, "t", "pos; m", ';');
  EXPECT_EQ(out.str().substr(0, out.str().find('\n')), "t;\"pos; m\";t_eval;d0;d1;d2;status");
  EXPECT_NE(out.str().find("\n1735689600.123456;0;;;;;not-ready\n"), std::string::npos)
      << out.str().substr(0, 200);
  std::istringstream back(out.str());
  const CsvColumns r =
      ReadCsvColumns(back, "out.csv", {"t", "pos; m", "t_eval", "d0", "d1", "d2"}, ';');
  ASSERT_EQ(r.rows(), 30u);
  EXPECT_EQ(r.column("t"), csv.column("t"));  // bit for bit
  EXPECT_EQ(r.column("pos; m"), csv.column("pos; m"));
  int estimated = 0;
  for (std::size_t k = 0; k < 30; ++k) {
    if (e.used.status[k] == EstimateStatus::kNotReady) {
      EXPECT_TRUE(std::isnan(r.column("d1")[k]));
      continue;
    }
    ++estimated;
    EXPECT_EQ(r.column("t_eval")[k], e.used.t_s[k]);
    EXPECT_EQ(r.column("d1")[k], e.used.value[k]);
    for (int d = 0; d <= 2; ++d) {
      EXPECT_EQ(r.column("d" + std::to_string(d))[k], e.used.all[3 * k + d]) << k << " d" << d;
    }
    // y = 0.5 i − 0.01 i², i = (t − t0)/1 ms: dy/dt = (0.5 − 0.02 i)·1000, d²y/dt² = −2e4.
    EXPECT_NEAR(e.used.all[3 * k + 2], -2e4, 1e-2 * 2e4);
  }
  EXPECT_EQ(estimated, 20);
}

}  // namespace
}  // namespace derivlab::analysis

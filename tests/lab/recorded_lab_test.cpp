// A recorded log in the live lab: derivlab-plant plays a CSV back (rate 0: as fast as the
// readers take it, lossless) to derivlab-estimator; per sample, the estimates on the topic are
// the ones analysis::EstimateSignal (what `derivlab estimate` prints) computes in-process on the
// same CSV, and the plant's ground truth is the offline reference the same way. DDS domain 37.
// No timing asserts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "lab_harness.h"

namespace derivlab::labtest {
namespace {

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// Jittered timestamps (non-uniform windows), one repeated time (left out by the plant and by
// EstimateSignal), one NaN value (published; refused by the estimator as by EstimateSignal).
std::string LogCsv() {
  std::ostringstream o;
  o << "# recorded test log\ntime,y,other\n";
  for (int k = 0; k < 600; ++k) {
    const double t = 0.002 * k + ((k * 7919) % 5 == 0 ? 0.0003 : 0.0);
    const double y = std::sin(2.0 * t) + 0.3 * std::cos(7.0 * t) + 0.001 * ((k * 31) % 13 - 6);
    if (k == 300) o << Num(t) << ",nan,1\n";
    else o << Num(t) << "," << Num(y) << ",1\n";
    if (k == 200) o << Num(t) << ",5,1\n";  // same time again
  }
  return o.str();
}

TEST(RecordedLab, EstimatesOnTheTopicAreTheOfflineComputationOnTheSameCsv) {
  UseDomain(37);
  const auto dir = ScratchDir("recorded");
  const auto csv_path = WriteFile(dir, "log.csv", LogCsv());
  std::ifstream in(csv_path);
  const analysis::CsvColumns csv = analysis::ReadCsvColumns(in, csv_path.string(), {"time", "y"});
  const analysis::SignalRows rows = analysis::SortSignalRows(csv, "time", "y");
  const double ts_s = analysis::MedianSpacing(rows.used_t_s);
  const int n = 20;

  Collector col;
  Process est({Bin("derivlab-estimator"), "--config",
               WriteFile(dir, "est.textproto",
                         "name: \"est\"\nts_s: " + Num(ts_s) + "\nsigma: 0.001\nsource: \"log\"\nlossless: true\n"
                         "health_period_s: 0.5\nvariant { id: \"ls\" channel: \"y\" deriv: 1 order: 2 window_s: " +
                             Num(n * ts_s) + " at: \"end\" }\n")},
              dir / "est.log");
  ASSERT_TRUE(col.WaitForEstimators(1, 30));
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto",
                           "name: \"log\"\nwait_for_subscribers: 1\nwait_for_truth_subscribers: 1\n"
                           "start_timeout_s: 60\nhealth_period_s: 0.5\nrecorded { file: \"log.csv\" "
                           "time_column: \"time\" channels: \"y\" rate: 0 reference { order: 1 window_s: " +
                               Num(10 * ts_s) + " } }\n")},
                dir / "plant.log");
  // The plant publishes every row with a usable time: all but the repeated one.
  const std::size_t published = csv.rows() - 1;
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("ls") >= published; }, 120))
      << col.Count("ls") << " of " << published << "\nplant log:\n" << plant.Log() << "\nestimator log:\n" << est.Log();
  ASSERT_TRUE(plant.Wait(60));
  EXPECT_EQ(plant.exit_code(), 0) << plant.Log();  // the log ended
  EXPECT_NE(plant.Log().find("log.csv:204: time"), std::string::npos) << plant.Log();  // the repeated row

  // The input row of each published sample: rows in order, without the repeated time.
  std::vector<std::size_t> row_of;
  for (std::size_t r = 0; r < rows.rows(); ++r)
    if (rows.fate[r] != estimator::Refusal::kDuplicate) row_of.push_back(r);
  ASSERT_EQ(row_of.size(), published);

  estimator::StreamConfig c;
  c.order = 2;
  c.n = n;
  c.ts_s = ts_s;
  const analysis::SignalEstimate want = analysis::EstimateSignal(rows, {.config = c, .deriv = 1});
  const std::vector<analysis::RowEstimate> want_rows = analysis::RowEstimates(want);
  const auto got = col.Estimates("ls");
  ASSERT_EQ(got.size(), published);
  std::size_t compared = 0, rejected = 0;
  for (const Est& e : got) {
    ASSERT_LT(e.source_seq, published);
    const std::size_t r = row_of[e.source_seq];
    EXPECT_EQ(e.sample_t_s, rows.t_s[r]) << "sample " << e.source_seq;
    if (rows.fate[r] == estimator::Refusal::kNonFinite) {
      EXPECT_EQ(e.status, derivlab_msg_ESTIMATE_REJECTED);
      ++rejected;
      continue;
    }
    if (std::isnan(want_rows[r].value)) {
      EXPECT_TRUE(std::isnan(e.value)) << "sample " << e.source_seq << " status " << e.status;
      continue;
    }
    // The same samples through the same StreamingEstimator: the same doubles.
    EXPECT_EQ(e.value, want_rows[r].value) << "sample " << e.source_seq;
    ++compared;
  }
  EXPECT_EQ(rejected, 1u);
  EXPECT_GT(compared, published - 3 * n);

  // No truth columns: the ground truth's d1 is the offline reference of the same CSV.
  estimator::StreamConfig rc;
  rc.order = 1;
  rc.n = 10;
  rc.ts_s = ts_s;
  const analysis::SignalEstimate ref =
      analysis::EstimateSignal(rows, {.config = rc, .deriv = 1, .mode = estimator::BatchMode::kOffline});
  const std::vector<analysis::RowEstimate> ref_rows = analysis::RowEstimates(ref);
  const auto truth = col.Truth(0, 1);
  std::size_t ref_compared = 0;
  for (const auto& [seq, v] : truth) {
    ASSERT_LT(seq, published);
    const double w = ref_rows[row_of[seq]].value;
    if (std::isnan(w)) {
      EXPECT_TRUE(std::isnan(v)) << seq;
    } else {
      EXPECT_EQ(v, w) << seq;
      ++ref_compared;
    }
  }
  EXPECT_GT(ref_compared, 0u);
  est.Signal(SIGTERM);
  ASSERT_TRUE(est.Wait(30));
}

}  // namespace
}  // namespace derivlab::labtest

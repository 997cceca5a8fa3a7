#pragma once
/// @file
/// Derivatives of a recorded signal (two columns of a CSV file): bad rows sorted out with their
/// line numbers and never used, the causal or offline batch estimate on the actual (possibly
/// non-uniform) timestamps, one result per input row, and the counts of every outcome.

#include <cstddef>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "derivlab/analysis/csv.h"
#include "derivlab/estimator/refusal.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::analysis {

/// The rows of a recorded signal, each with its fate: refused (estimator::CheckSample against
/// the newest used row: not finite, duplicate or older time) or used.
struct SignalRows {
  std::string source;                       ///< the name used in messages (file or "stdin")
  std::vector<double> t_s;                  ///< time of every row, seconds (as read)
  std::vector<double> y;                    ///< signal of every row (as read)
  std::vector<std::size_t> lines;           ///< 1-based source line of every row
  std::vector<estimator::Refusal> fate;     ///< kNone for a used row
  std::vector<double> used_t_s, used_y;     ///< the used rows only, in order
  /// Source line numbers of the refused rows, by refusal.
  std::map<estimator::Refusal, std::vector<std::size_t>> rejected_lines;
  std::size_t rows() const { return lines.size(); }
  std::size_t rejected() const { return rows() - used_t_s.size(); }
};

/// Sorts the rows of columns `time_column` and `column` of `csv`. Throws std::runtime_error
/// naming the source and both columns when fewer than 2 rows are usable; std::out_of_range
/// when a column was not read.
SignalRows SortSignalRows(const CsvColumns& csv, const std::string& time_column,
                          const std::string& column);

/// The median spacing of strictly increasing timestamps `t_s` (at least 2), seconds.
double MedianSpacing(std::vector<double> t_s);

/// n for a window of `window_s` seconds on samples `spacing_s` apart (the median spacing of a
/// recorded signal): the nearest whole number, when it is ≥ 1 and within 1e-3 relative of
/// window_s / spacing_s; std::nullopt otherwise (the caller names its flag or argument).
std::optional<int> SamplesOnSpacing(double window_s, double spacing_s);

/// What to estimate from the used rows.
struct SignalSpec {
  estimator::StreamConfig config;  ///< the design (order, n, Ts, evaluation point), validated
  int deriv = 1;                   ///< derivative j ≤ config.order
  estimator::BatchMode mode = estimator::BatchMode::kCausal;
  bool all = false;                ///< also estimate d0..dM (SignalEstimate::used.all)
};

/// The estimate of every used row, counted by status.
struct SignalEstimate {
  SignalRows rows;
  estimator::BatchResult used;  ///< one entry per used row (rows.used_t_s)
  int deriv = 1;
  bool all = false;  ///< used.all holds d0..dM of every used row
  std::size_t ready = 0, degraded = 0, not_ready = 0;
  /// The not-ready used rows, by why they have no estimate.
  std::map<estimator::NotReady, std::size_t> not_ready_why;
  std::size_t estimated() const { return ready + degraded; }
};

/// Runs estimator::EstimateBatch on the used rows of `rows`; throws what it throws.
SignalEstimate EstimateSignal(SignalRows rows, const SignalSpec& spec);

/// The outcome of one input row: the estimate and the instant it refers to (NaN for a refused
/// or not-ready row) and its status ("ready", "degraded", "not-ready" or CsvStatus()).
struct RowEstimate {
  double t_eval_s = 0.0;
  double value = 0.0;
  const char* status = "";
};

/// One RowEstimate per input row of `e` (e.rows.rows() of them, in order).
std::vector<RowEstimate> RowEstimates(const SignalEstimate& e);

/// The status column of a refused row in the output CSV ("rejected-not-finite", ...).
const char* CsvStatus(estimator::Refusal r);

/// Writes a header and one line per input row: `<time_column>,<column>,t_eval,d<j>,status`, or
/// with e.all `<time_column>,<column>,t_eval,d0,...,d<M>,status`, fields separated by
/// `delimiter` (names quoted by CsvField when they need it). Numbers in their shortest exact
/// form (text::RoundTrip: they read back as the same double), empty for NaN, inf/-inf;
/// refused and not-ready rows have empty t_eval and estimates.
void WriteSignalEstimateCsv(std::ostream& out, const SignalEstimate& e,
                            const std::string& time_column, const std::string& column,
                            char delimiter = ',');

}  // namespace derivlab::analysis

#include "derivlab/analysis/estimate_signal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <utility>

#include "derivlab/text/number.h"

namespace derivlab::analysis {

SignalRows SortSignalRows(const CsvColumns& csv, const std::string& time_column,
                          const std::string& column) {
  SignalRows s;
  s.source = csv.source;
  s.t_s = csv.column(time_column);
  s.y = csv.column(column);
  s.lines = csv.lines;
  s.fate.assign(s.rows(), estimator::Refusal::kNone);
  for (std::size_t r = 0; r < s.rows(); ++r) {
    const std::optional<double> newest =
        s.used_t_s.empty() ? std::nullopt : std::optional(s.used_t_s.back());
    s.fate[r] = estimator::CheckSample(s.t_s[r], s.y[r], newest);
    if (s.fate[r] != estimator::Refusal::kNone) {
      s.rejected_lines[s.fate[r]].push_back(s.lines[r]);
    } else {
      s.used_t_s.push_back(s.t_s[r]);
      s.used_y.push_back(s.y[r]);
    }
  }
  if (s.used_t_s.size() < 2) {
    throw std::runtime_error(s.source + ": only " + std::to_string(s.used_t_s.size()) +
                             " usable rows of (" + time_column + ", " + column + ")");
  }
  return s;
}

double MedianSpacing(std::vector<double> t_s) {
  if (t_s.size() < 2) throw std::invalid_argument("MedianSpacing: fewer than 2 timestamps");
  std::vector<double> dt(t_s.size() - 1);
  for (std::size_t k = 1; k < t_s.size(); ++k) dt[k - 1] = t_s[k] - t_s[k - 1];
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

std::optional<int> SamplesOnSpacing(double window_s, double spacing_s) {
  const double ratio = window_s / spacing_s;
  if (!std::isfinite(ratio)) return std::nullopt;
  const long n = std::lround(ratio);
  if (n < 1 || std::abs(ratio - static_cast<double>(n)) > 1e-3 * ratio) return std::nullopt;
  return static_cast<int>(n);
}

SignalEstimate EstimateSignal(SignalRows rows, const SignalSpec& spec) {
  SignalEstimate e;
  e.deriv = spec.deriv;
  e.all = spec.all;
  e.used = estimator::EstimateBatch(rows.used_t_s, rows.used_y, spec.config, spec.deriv, spec.mode,
                                    spec.all);
  e.rows = std::move(rows);
  for (std::size_t k = 0; k < e.used.status.size(); ++k) {
    switch (e.used.status[k]) {
      case estimator::EstimateStatus::kNotReady:
        ++e.not_ready;
        ++e.not_ready_why[e.used.why[k]];
        break;
      case estimator::EstimateStatus::kDegraded: ++e.degraded; break;
      case estimator::EstimateStatus::kReady: ++e.ready; break;
    }
  }
  return e;
}

const char* CsvStatus(estimator::Refusal r) {
  switch (r) {
    case estimator::Refusal::kNonFinite: return "rejected-not-finite";
    case estimator::Refusal::kDuplicate: return "rejected-duplicate-time";
    case estimator::Refusal::kOutOfOrder: return "rejected-out-of-order";
    case estimator::Refusal::kNone:       // used: the row has an estimate status instead
    case estimator::Refusal::kNoChannel:  // a CSV row has both columns or is an error
      break;
  }
  return "?";
}

namespace {

std::string CsvNumber(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "" : (v > 0 ? "inf" : "-inf");
  return text::RoundTrip(v);
}

}  // namespace

std::vector<RowEstimate> RowEstimates(const SignalEstimate& e) {
  const SignalRows& s = e.rows;
  std::vector<RowEstimate> out(s.rows(), RowEstimate{NAN, NAN, ""});
  std::size_t k = 0;  // index into the used rows
  for (std::size_t r = 0; r < s.rows(); ++r) {
    if (s.fate[r] != estimator::Refusal::kNone) {
      out[r].status = CsvStatus(s.fate[r]);
      continue;
    }
    const estimator::EstimateStatus st = e.used.status[k];
    out[r].status = estimator::ToString(st);
    if (st != estimator::EstimateStatus::kNotReady) {
      out[r].t_eval_s = e.used.t_s[k];
      out[r].value = e.used.value[k];
    }
    ++k;
  }
  return out;
}

void WriteSignalEstimateCsv(std::ostream& out, const SignalEstimate& e,
                            const std::string& time_column, const std::string& column,
                            char delimiter) {
  const int first = e.all ? 0 : e.deriv;
  const int last = e.all ? e.used.order : e.deriv;
  const std::size_t width = static_cast<std::size_t>(e.used.order) + 1;
  out << CsvField(time_column, delimiter) << delimiter << CsvField(column, delimiter)
      << delimiter << "t_eval";
  for (int k = first; k <= last; ++k) out << delimiter << "d" << k;
  out << delimiter << "status\n";
  const std::vector<RowEstimate> rows = RowEstimates(e);
  std::size_t used = 0;  // index into the used rows
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const bool is_used = e.rows.fate[r] == estimator::Refusal::kNone;
    // CsvNumber writes NaN as an empty field: refused and not-ready rows have no estimate.
    out << CsvNumber(e.rows.t_s[r]) << delimiter << CsvNumber(e.rows.y[r]) << delimiter
        << CsvNumber(rows[r].t_eval_s);
    if (!e.all) {
      out << delimiter << CsvNumber(rows[r].value);
    } else {
      for (int k = first; k <= last; ++k) {
        out << delimiter
            << (is_used ? CsvNumber(e.used.all[used * width + static_cast<std::size_t>(k)]) : "");
      }
    }
    out << delimiter << rows[r].status << "\n";
    used += is_used;
  }
}

}  // namespace derivlab::analysis

// derivlab estimate: derivatives of a recorded signal (CSV in, CSV out; pipes allowed).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/csv.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::cli {
namespace {

struct EstimateArgs {
  std::string input;
  std::string output = "-";
  std::string time_column = "t";
  std::string column = "y";
  int deriv = 1;
  int order = -1;  // default M = j
  double window_s = NAN;
  double ts_s = NAN;
  std::string at = "end";
  std::string mode = "causal";
};

// The status column of a refused row (the file format's words for the refusals of a CSV).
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

// "lines 5, 9, 12 and 3 more"
std::string LineList(const std::vector<std::size_t>& lines) {
  std::string s = lines.size() == 1 ? "line " : "lines ";
  const std::size_t shown = std::min<std::size_t>(lines.size(), 10);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + std::to_string(lines[i]);
  if (lines.size() > shown) s += " and " + std::to_string(lines.size() - shown) + " more";
  return s;
}

void RunEstimate(const EstimateArgs& a, bool ts_given, bool at_given) {
  const int order = a.order < 0 ? a.deriv : a.order;
  flags::RequireDerivOrder(a.deriv, order);
  flags::RequirePositive("--window", a.window_s, "seconds");
  if (ts_given) flags::RequirePositive("--ts", a.ts_s, "seconds");
  estimator::BatchMode mode;
  if (a.mode == "causal") {
    mode = estimator::BatchMode::kCausal;
  } else if (a.mode == "offline") {
    mode = estimator::BatchMode::kOffline;
    if (at_given) throw UsageError("--at " + a.at + " cannot be used with --mode offline "
                                   "(offline estimates refer to their own sample)");
  } else {
    throw UsageError("--mode " + a.mode + " is not causal or offline");
  }
  if (a.time_column == a.column) {
    throw UsageError("--column " + a.column + " is the same as --time-column");
  }

  // Read the two columns.
  analysis::CsvColumns csv;
  if (a.input == "-") {
    csv = analysis::ReadCsvColumns(std::cin, "stdin", {a.time_column, a.column});
  } else {
    std::ifstream in(a.input);
    if (!in) throw UsageError("--input " + a.input + ": cannot open (" + std::strerror(errno) + ")");
    csv = analysis::ReadCsvColumns(in, a.input, {a.time_column, a.column});
  }
  const auto& t_all = csv.column(a.time_column);
  const auto& y_all = csv.column(a.column);
  const std::size_t rows = csv.rows();

  // Bad samples are sorted out here, with their line numbers, and never reach the estimator.
  std::vector<estimator::Refusal> fate(rows, estimator::Refusal::kNone);
  std::map<estimator::Refusal, std::vector<std::size_t>> bad;  // line numbers by refusal
  std::vector<double> t, y;
  for (std::size_t r = 0; r < rows; ++r) {
    fate[r] = estimator::CheckSample(t_all[r], y_all[r],
                                     t.empty() ? std::nullopt : std::optional(t.back()));
    if (fate[r] != estimator::Refusal::kNone) {
      bad[fate[r]].push_back(csv.lines[r]);
    } else {
      t.push_back(t_all[r]);
      y.push_back(y_all[r]);
    }
  }
  if (t.size() < 2) {
    throw std::runtime_error(csv.source + ": only " + std::to_string(t.size()) +
                             " usable rows of (" + a.time_column + ", " + a.column + ")");
  }

  // The nominal sampling time: --ts, or the median spacing of the file's timestamps.
  double ts_s = a.ts_s;
  int n = 0;
  if (ts_given) {
    n = flags::WindowSamples(a.window_s, ts_s);
  } else {
    std::vector<double> dt(t.size() - 1);
    for (std::size_t k = 1; k < t.size(); ++k) dt[k - 1] = t[k] - t[k - 1];
    std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
    ts_s = dt[dt.size() / 2];
    const double ratio = a.window_s / ts_s;
    n = static_cast<int>(std::lround(ratio));
    if (n < 1 || std::abs(ratio - n) > 1e-3 * ratio) {
      throw UsageError("--window " + flags::Num(a.window_s) + " is not a whole number of the "
                       "file's median sample spacing " + flags::Num(ts_s) + " s (" +
                       flags::Num(ratio) + "); pass --ts");
    }
  }
  estimator::StreamConfig config;
  config.order = order;
  config.n = n;
  config.ts_s = ts_s;
  config.at = flags::ParseAt(a.at, n * ts_s);
  flags::Refused("the estimator refused the design", [&] {
    config.Validate();
    return 0;
  });
  const estimator::BatchResult result = estimator::EstimateBatch(t, y, config, a.deriv, mode);

  // Write one output row per input row.
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (a.output != "-") {
    file.open(a.output);
    if (!file) {
      throw UsageError("--output " + a.output + ": cannot write (" + std::strerror(errno) + ")");
    }
    out = &file;
  }
  const std::string dname = "d" + std::to_string(a.deriv);
  *out << a.time_column << "," << a.column << ",t_eval," << dname << ",status\n";
  char buf[128];
  auto num = [&buf](double v) -> std::string {
    if (!std::isfinite(v)) return std::isnan(v) ? "" : (v > 0 ? "inf" : "-inf");
    std::snprintf(buf, sizeof buf, "%.12g", v);
    return buf;
  };
  std::size_t not_ready = 0, degraded = 0, ready = 0;
  std::size_t k = 0;  // index into the used rows
  for (std::size_t r = 0; r < rows; ++r) {
    *out << num(t_all[r]) << "," << num(y_all[r]) << ",";
    if (fate[r] != estimator::Refusal::kNone) {
      *out << ",," << CsvStatus(fate[r]) << "\n";
      continue;
    }
    const estimator::EstimateStatus s = result.status[k];
    if (s == estimator::EstimateStatus::kNotReady) {
      ++not_ready;
      *out << ",," << estimator::ToString(s) << "\n";
    } else {
      (s == estimator::EstimateStatus::kDegraded ? degraded : ready)++;
      *out << num(result.t_s[k]) << "," << num(result.value[k]) << "," << estimator::ToString(s) << "\n";
    }
    ++k;
  }
  out->flush();
  if (!*out) throw std::runtime_error("writing " + (a.output == "-" ? std::string("stdout") : a.output) + " failed");

  // The report: everything counted, nothing dropped silently.
  std::fprintf(stderr,
               "estimate: %s: %zu rows; design j=%d M=%d n=%d Ts=%g s T=%g s (%s); %zu estimated "
               "(%zu ready, %zu degraded by gaps or non-uniform spacing), %zu not ready\n",
               csv.source.c_str(), rows, a.deriv, order, n, ts_s, n * ts_s,
               ts_given ? "Ts from --ts" : "Ts = median spacing", ready + degraded, ready,
               degraded, not_ready);
  std::size_t rejected = 0;
  for (const auto& [refusal, lines] : bad) rejected += lines.size();
  if (rejected > 0) {
    std::fprintf(stderr, "estimate: %zu rows rejected (left without estimate):\n", rejected);
    for (const auto& [refusal, what] :
         {std::pair{estimator::Refusal::kNonFinite, "with a NaN/empty/infinite value"},
          std::pair{estimator::Refusal::kDuplicate, "with a duplicate timestamp"},
          std::pair{estimator::Refusal::kOutOfOrder, "with a timestamp older than the row before"}}) {
      const auto it = bad.find(refusal);
      if (it == bad.end()) continue;
      std::fprintf(stderr, "  %zu %s: %s\n", it->second.size(), what, LineList(it->second).c_str());
    }
  }
}

const bool kRegistered = RegisterCommand("estimate", [](CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* sub = app.add_subcommand(
      "estimate",
      "Estimate a derivative of a recorded signal: CSV in (file or - for stdin), CSV out with "
      "columns <time>,<column>,t_eval,d<J>,status; timestamps may be non-uniform");
  sub->add_option("--input", args->input, "input CSV file, or - for stdin")->required();
  sub->add_option("--output", args->output, "output CSV file, or - for stdout")
      ->capture_default_str();
  sub->add_option("--time-column", args->time_column, "name of the time column (seconds)")
      ->capture_default_str();
  sub->add_option("--column", args->column, "name of the signal column")->capture_default_str();
  sub->add_option("--deriv", args->deriv, "derivative j to estimate")->capture_default_str();
  sub->add_option("--order", args->order, "polynomial order M >= j (default: M = j)");
  sub->add_option("--window", args->window_s, "window length T in seconds")->required();
  auto* ts = sub->add_option("--ts", args->ts_s,
                             "nominal sampling time in seconds (default: the median spacing)");
  auto* at = sub->add_option("--at", args->at,
                             "causal evaluation point: end, center or seconds after the oldest "
                             "sample")
                 ->capture_default_str();
  sub->add_option("--mode", args->mode,
                  "causal (online, window ends at each sample) or offline (delay removed, "
                  "window centred on each sample)")
      ->capture_default_str();
  sub->callback([args, ts, at] { RunEstimate(*args, ts->count() > 0, at->count() > 0); });
});

}  // namespace
}  // namespace derivlab::cli

// derivlab estimate: derivatives of a recorded signal (CSV or a lab's MCAP recording in, CSV
// out; pipes allowed).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "derivlab/estimator/streaming.h"
#ifdef DERIVLAB_HAVE_MCAP
#include "derivlab/mcap/measurements.h"
#endif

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
  std::string delimiter = ",";
  bool all = false;
  bool json = false;
  std::string channel;  // MCAP input: the measurement channel ("" = the only one)
  std::string source;   // MCAP input: the plant source ("" = the only one)
};

// What an MCAP input was read as (empty for a CSV).
struct RecordingInfo {
  bool mcap = false;
  std::string source, channel;
  std::vector<std::string> problems;
};

// "lines 5, 9, 12 and 3 more" (`unit` "line", or "sample" for a recording)
std::string LineList(const std::vector<std::size_t>& lines, const std::string& unit) {
  std::string s = unit + (lines.size() == 1 ? " " : "s ");
  const std::size_t shown = std::min<std::size_t>(lines.size(), 10);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + std::to_string(lines[i]);
  if (lines.size() > shown) s += " and " + std::to_string(lines.size() - shown) + " more";
  return s;
}

// The field delimiter of --delimiter, or UsageError naming the flag and the value.
char Delimiter(const std::string& text) {
  try {
    return analysis::ParseCsvDelimiter(text);
  } catch (const std::invalid_argument& e) {
    std::string shown;
    for (const char c : text) {
      shown += c == '\n' ? "\\n" : c == '\r' ? "\\r" : c == '\t' ? "\\t" : std::string(1, c);
    }
    throw UsageError("--delimiter '" + shown + "' " + e.what());
  }
}

// --mode, after the checks of the flags that need no input.
estimator::BatchMode CheckFlags(const EstimateArgs& a, bool ts_given, bool at_given) {
  flags::RequireDerivOrder(a.deriv, a.order < 0 ? a.deriv : a.order);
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
  if (a.json && a.output == "-") {
    throw UsageError("--json prints the summary on stdout: write the CSV to a file with --output");
  }
  return mode;
}

// A lab recording: --input ends in .mcap or starts with the MCAP magic.
bool IsRecording(const EstimateArgs& a) {
  if (a.input == "-") return false;
  if (a.input.size() >= 5 && a.input.compare(a.input.size() - 5, 5, ".mcap") == 0) return true;
#ifdef DERIVLAB_HAVE_MCAP
  return mcap::HasMcapMagic(a.input);
#else
  return false;
#endif
}

// The recorded measurements of one channel as the two columns t_s and <channel>, each row
// numbered by its sample; damage of the file is a warning on stderr (its complete chunks are
// used).
analysis::CsvColumns ReadRecording(const EstimateArgs& a, RecordingInfo& info) {
#ifdef DERIVLAB_HAVE_MCAP
  mcap::RecordedSignal signal;
  try {
    signal = mcap::ReadRecordedMeasurements(a.input, a.channel, a.source);
  } catch (const mcap::ReadError& e) {
    throw UsageError(std::string("--input ") + e.what());
  }
  // The reader used every complete chunk before the damage; a bad sample is skipped alone.
  for (const std::string& p : signal.problem_text) {
    std::fprintf(stderr, "warning: %s\n", p.c_str());
  }
  info = {.mcap = true, .source = signal.source, .channel = signal.channel,
          .problems = signal.problem_text};
  analysis::CsvColumns columns;
  columns.source = signal.file;
  columns.names = {"t_s", signal.channel};
  columns.values = {std::move(signal.t_s), std::move(signal.value)};
  columns.lines = std::move(signal.sample);
  return columns;
#else
  (void)info;
  throw UsageError("--input " + a.input + ": this derivlab was built without MCAP support "
                   "(zstd missing)");
#endif
}

analysis::CsvColumns ReadInput(const EstimateArgs& a, char delimiter) {
  if (a.input == "-") {
    return analysis::ReadCsvColumns(std::cin, "stdin", {a.time_column, a.column}, delimiter);
  }
  std::ifstream in(a.input);
  if (!in) throw UsageError("--input " + a.input + ": cannot open (" + std::strerror(errno) + ")");
  return analysis::ReadCsvColumns(in, a.input, {a.time_column, a.column}, delimiter);
}

// The design: Ts from --ts, or the median spacing of the used rows' timestamps.
estimator::StreamConfig Design(const EstimateArgs& a, bool ts_given,
                               const analysis::SignalRows& rows) {
  estimator::StreamConfig config;
  config.order = a.order < 0 ? a.deriv : a.order;
  if (ts_given) {
    config.ts_s = a.ts_s;
    config.n = flags::WindowSamples(a.window_s, a.ts_s);
  } else {
    config.ts_s = analysis::MedianSpacing(rows.used_t_s);
    const std::optional<int> n = analysis::SamplesOnSpacing(a.window_s, config.ts_s);
    if (!n) {
      throw UsageError("--window " + flags::Num(a.window_s) + " is not a whole number of the "
                       "file's median sample spacing " + flags::Num(config.ts_s) + " s (" +
                       flags::Num(a.window_s / config.ts_s) + "); pass --ts");
    }
    config.n = *n;
  }
  config.at = flags::ParseAt(a.at, config.n * config.ts_s);
  flags::Refused("the estimator refused the design", [&] {
    config.Validate();
    return 0;
  });
  return config;
}

void WriteOutput(const EstimateArgs& a, const analysis::SignalEstimate& e, char delimiter) {
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (a.output != "-") {
    file.open(a.output);
    if (!file) {
      throw UsageError("--output " + a.output + ": cannot write (" + std::strerror(errno) + ")");
    }
    out = &file;
  }
  analysis::WriteSignalEstimateCsv(*out, e, a.time_column, a.column, delimiter);
  out->flush();
  if (!*out) throw std::runtime_error("writing " + (a.output == "-" ? std::string("stdout") : a.output) + " failed");
}

// The report: everything counted, nothing dropped silently.
void Report(const analysis::SignalEstimate& e, const estimator::StreamConfig& c, bool ts_given,
            const RecordingInfo& info) {
  std::string why;
  for (const auto& [reason, count] : e.not_ready_why) {
    why += (why.empty() ? " (" : ", ") + std::to_string(count) + " " + estimator::ToString(reason);
  }
  if (!why.empty()) why += ")";
  const std::string what =
      info.mcap ? e.rows.source + " (source " + info.source + ", channel " + info.channel + ")"
                : e.rows.source;
  std::fprintf(stderr,
               "estimate: %s: %zu rows; design j=%d M=%d n=%d Ts=%g s T=%g s (%s); %zu estimated "
               "(%zu ready, %zu degraded by gaps or non-uniform spacing), %zu not ready%s\n",
               what.c_str(), e.rows.rows(), e.deriv, c.order, c.n, c.ts_s, c.n * c.ts_s,
               ts_given ? "Ts from --ts" : "Ts = median spacing", e.estimated(), e.ready,
               e.degraded, e.not_ready, why.c_str());
  if (e.rows.rejected() == 0) return;
  std::fprintf(stderr, "estimate: %zu rows rejected (left without estimate):\n", e.rows.rejected());
  for (const auto& [refusal, what] :
       {std::pair{estimator::Refusal::kNonFinite, "with a NaN/empty/infinite value"},
        std::pair{estimator::Refusal::kDuplicate, "with a duplicate timestamp"},
        std::pair{estimator::Refusal::kOutOfOrder, "with a timestamp older than the row before"}}) {
    const auto it = e.rows.rejected_lines.find(refusal);
    if (it == e.rows.rejected_lines.end()) continue;
    std::fprintf(stderr, "  %zu %s: %s\n", it->second.size(), what,
                 LineList(it->second, info.mcap ? "sample" : "line").c_str());
  }
}

// The --json summary: what was read, what became of every row, and the design used.
nlohmann::json Summary(const EstimateArgs& a, const analysis::SignalEstimate& e,
                       const estimator::StreamConfig& c, bool ts_given,
                       const RecordingInfo& info) {
  nlohmann::json j;
  j["input"] = e.rows.source;
  j["output"] = a.output;
  j["rows"] = e.rows.rows();
  j["estimated"] = e.estimated();
  j["ready"] = e.ready;
  j["degraded"] = e.degraded;
  j["not_ready"] = e.not_ready;
  nlohmann::json why = nlohmann::json::object();
  for (const auto& [reason, count] : e.not_ready_why) why[estimator::ToString(reason)] = count;
  j["not_ready_by_reason"] = why;
  j["refused"] = e.rows.rejected();
  nlohmann::json refused = nlohmann::json::object();
  for (const estimator::Refusal r : {estimator::Refusal::kNonFinite, estimator::Refusal::kDuplicate,
                                     estimator::Refusal::kOutOfOrder}) {
    const auto it = e.rows.rejected_lines.find(r);
    const std::vector<std::size_t> none;
    const auto& lines = it == e.rows.rejected_lines.end() ? none : it->second;
    refused[analysis::CsvStatus(r)] = {{"count", lines.size()}, {"lines", lines}};
  }
  j["refused_by_reason"] = refused;
  j["columns"] = {{"time", a.time_column}, {"signal", a.column}};
  // A recording's rows are numbered by sample where a CSV's "lines" are its line numbers.
  if (info.mcap) {
    j["recording"] = {
        {"source", info.source}, {"channel", info.channel}, {"problems", info.problems}};
  }
  j["design"] = {{"deriv", e.deriv},
                 {"order", c.order},
                 {"n", c.n},
                 {"samples", c.n + 1},
                 {"ts_s", c.ts_s},
                 {"ts_from", ts_given ? "--ts" : "median spacing"},
                 {"window_s", c.n * c.ts_s},
                 {"at", c.at.ToString()},
                 {"eval_offset_s", c.at.OffsetIn(c.n * c.ts_s)},
                 {"mode", a.mode},
                 {"all", a.all}};
  return j;
}

void RunEstimate(EstimateArgs a, bool ts_given, bool at_given, bool columns_given) {
  const estimator::BatchMode mode = CheckFlags(a, ts_given, at_given);
  const char delimiter = Delimiter(a.delimiter);
  const bool recording = IsRecording(a);
  if (recording && columns_given) {
    throw UsageError("--time-column/--column name CSV columns: pick a recording's measurement "
                     "channel with --channel (and the plant with --source)");
  }
  if (!recording && (!a.channel.empty() || !a.source.empty())) {
    throw UsageError("--channel/--source pick from an MCAP recording; --input " + a.input +
                     " is read as CSV (name its columns with --time-column/--column)");
  }
  RecordingInfo info;
  analysis::CsvColumns columns;
  if (recording) {
    columns = ReadRecording(a, info);
    a.time_column = columns.names[0];
    a.column = columns.names[1];
  } else {
    columns = ReadInput(a, delimiter);
  }
  analysis::SignalRows rows = analysis::SortSignalRows(columns, a.time_column, a.column);
  const estimator::StreamConfig config = Design(a, ts_given, rows);
  const analysis::SignalEstimate e = analysis::EstimateSignal(
      std::move(rows), {.config = config, .deriv = a.deriv, .mode = mode, .all = a.all});
  WriteOutput(a, e, delimiter);
  Report(e, config, ts_given, info);
  if (a.json) std::cout << Summary(a, e, config, ts_given, info).dump(2) << "\n";
}

const bool kRegistered = RegisterCommand("estimate", [](CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* sub = app.add_subcommand(
      "estimate",
      "Estimate a derivative of a recorded signal: CSV in (file or - for stdin, RFC 4180 quoting) "
      "or a lab recording (.mcap: one derivlab/measurement channel, columns t_s,<channel>), "
      "CSV out with columns <time>,<column>,t_eval,d<J>,status (with --all d0..d<M>); numbers "
      "are written in their shortest exact form; timestamps may be non-uniform");
  sub->add_option("--input", args->input,
                  "input CSV file, - for stdin, or an MCAP recording (.mcap or MCAP magic)")
      ->required();
  sub->add_option("--channel", args->channel,
                  "recording: the measurement channel to estimate (default: the only one)");
  sub->add_option("--source", args->source,
                  "recording: the plant source whose measurements are read (default: the only "
                  "one)");
  sub->add_option("--output", args->output, "output CSV file, or - for stdout")
      ->capture_default_str();
  auto* time_column =
      sub->add_option("--time-column", args->time_column, "name of the time column (seconds)")
          ->capture_default_str();
  auto* column =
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
  sub->add_option("--delimiter", args->delimiter,
                  "field delimiter of the input and the output: one character, or tab")
      ->capture_default_str();
  sub->add_flag("--all", args->all, "write every derivative d0..d<M> of the fit, not only d<J>");
  sub->add_flag("--json", args->json,
                "print a summary as JSON on stdout (rows, ready, degraded, not ready and refused "
                "by reason, the design); needs --output FILE for the CSV");
  sub->callback([args, ts, at, time_column, column] {
    RunEstimate(*args, ts->count() > 0, at->count() > 0,
                time_column->count() + column->count() > 0);
  });
});

}  // namespace
}  // namespace derivlab::cli

// derivlab tune: each chosen differentiator family tuned on a recorded signal with a known
// derivative (analysis::Tune: one optimiser, the same budget for every family). This file
// checks the flags, reads the CSV and prints.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_families.h"
#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "derivlab/analysis/tune.h"

namespace derivlab::cli {
namespace {

struct TuneArgs {
  std::string input;
  std::string time_column = "t";
  std::string column = "y";
  std::string truth_column;
  int deriv = 1;
  std::string family = "all";
  int budget = 60;
  std::uint64_t seed = 0;
  double warmup_s = NAN;
  bool json = false;
};

// The signal of the file: uniform, finite, strictly increasing times; a bad file throws
// std::runtime_error naming the file, the line and the column.
analysis::TruthSignal ReadSignal(const TuneArgs& a) {
  std::ifstream in(a.input);
  if (!in) throw UsageError("--input " + a.input + ": cannot open (" + std::strerror(errno) + ")");
  const analysis::CsvColumns cols =
      analysis::ReadCsvColumns(in, a.input, {a.time_column, a.column, a.truth_column});
  analysis::TruthSignal s;
  s.name = a.input;
  s.t_s = cols.column(a.time_column);
  s.y = cols.column(a.column);
  s.truth = cols.column(a.truth_column);
  for (std::size_t k = 0; k < cols.rows(); ++k) {
    for (const std::string* name : {&a.time_column, &a.column, &a.truth_column}) {
      if (!std::isfinite(cols.column(*name)[k])) {
        throw std::runtime_error(a.input + ":" + std::to_string(cols.lines[k]) + ": column " +
                                 *name + " is not a finite number");
      }
    }
    if (k > 0 && !(s.t_s[k] > s.t_s[k - 1])) {
      throw std::runtime_error(a.input + ":" + std::to_string(cols.lines[k]) + ": column " +
                               a.time_column + " " + flags::Num(s.t_s[k]) +
                               " is not after the row before");
    }
  }
  if (cols.rows() < 32) {
    throw std::runtime_error(a.input + ": " + std::to_string(cols.rows()) +
                             " rows, the tuner needs at least 32");
  }
  s.ts_s = analysis::MedianSpacing(s.t_s);
  return s;
}

void RunTune(const TuneArgs& a, bool warmup_given) {
  if (a.deriv < 1 || a.deriv > estimator::kMaxOrder) {
    throw UsageError("--deriv " + std::to_string(a.deriv) + " is outside 1.." +
                     std::to_string(estimator::kMaxOrder));
  }
  if (a.budget < 4) throw UsageError("--budget " + std::to_string(a.budget) + " is below 4");
  if (a.truth_column.empty()) throw UsageError("--truth-column is required");
  if (a.truth_column == a.column || a.truth_column == a.time_column || a.column == a.time_column) {
    throw UsageError("--column " + a.column + ", --truth-column " + a.truth_column +
                     " and --time-column " + a.time_column + " must be three different columns");
  }
  if (warmup_given && (!std::isfinite(a.warmup_s) || a.warmup_s < 0.0)) {
    throw UsageError("--warmup " + flags::Num(a.warmup_s) + " must be a time >= 0 in seconds");
  }
  const std::vector<estimator::Family> families = ParseFamilies("--family", a.family);
  analysis::TruthSignal s = ReadSignal(a);
  // Default warm-up: a quarter of the record, at most 600 samples.
  const std::size_t warm =
      warmup_given ? static_cast<std::size_t>(std::min(  // in double until clamped
                         static_cast<double>(s.t_s.size()), std::ceil(a.warmup_s / s.ts_s - 1e-9)))
                   : std::min<std::size_t>(600, s.t_s.size() / 4);
  if (warm + 16 > s.t_s.size()) {
    throw UsageError("--warmup " + flags::Num(a.warmup_s) + " leaves fewer than 16 of the " +
                     std::to_string(s.t_s.size()) + " rows to score");
  }
  s.first_scored = warm;

  nlohmann::json out;
  out["input"] = a.input;
  out["rows"] = s.t_s.size();
  out["ts_s"] = s.ts_s;
  out["deriv"] = a.deriv;
  out["warmup_samples"] = warm;
  out["budget"] = a.budget;
  out["seed"] = a.seed;
  out["families"] = nlohmann::json::array();
  if (!a.json) {
    std::printf("tune: %s: %zu rows, Ts = %g s (median spacing), derivative %d of %s against %s, "
                "scored after %zu warm-up samples, %d runs per family (seed %llu)\n\n",
                a.input.c_str(), s.t_s.size(), s.ts_s, a.deriv, a.column.c_str(),
                a.truth_column.c_str(), warm, a.budget, static_cast<unsigned long long>(a.seed));
    std::printf("  %-12s %12s %11s %6s  %s\n", "family", "RMSE", "delay [ms]", "runs", "params");
  }
  for (const estimator::Family f : families) {
    analysis::TuneSpec spec;
    spec.family = f;
    spec.deriv = a.deriv;
    spec.budget = a.budget;
    spec.seed = a.seed;
    spec.max_window = std::max<int>(static_cast<int>(warm), a.deriv + 3);
    const analysis::TuneResult r = analysis::Tune(spec, s);
    const analysis::RunScore sc = analysis::ScoreRun(r.spec, s);
    out["families"].push_back({{"family", estimator::ToString(f)},
                               {"params", r.spec.ParamsText()},
                               {"rmse", r.rmse},
                               {"delay_s", sc.delay_s},
                               {"r2", sc.r2},
                               {"tv", sc.tv},
                               {"evaluations", r.evaluations}});
    if (!a.json) {
      std::printf("  %-12s %12.5g %11.3f %6d  %s\n", estimator::ToString(f), r.rmse,
                  sc.delay_s * 1e3, r.evaluations, r.spec.ParamsText().c_str());
      std::fflush(stdout);
    }
  }
  if (a.json) std::cout << out.dump(2) << "\n";
}

const bool kRegistered = RegisterCommand("tune", [](CLI::App& app) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "tune",
      "Tune differentiator families on a CSV signal with a known derivative: every family gets "
      "the same optimiser (Latin hypercube, then coordinate search) and the same number of runs, "
      "minimising the RMSE of the J-th derivative after a warm-up; prints the tuned parameters, "
      "RMSE, delay and runs");
  sub->add_option("--input", args->input, "input CSV file")->required();
  sub->add_option("--time-column", args->time_column, "name of the time column (seconds)")
      ->capture_default_str();
  sub->add_option("--column", args->column, "name of the signal column")->capture_default_str();
  sub->add_option("--truth-column", args->truth_column,
                  "name of the column with the true J-th derivative")
      ->required();
  sub->add_option("--deriv", args->deriv, "derivative J")->capture_default_str();
  sub->add_option("--family", args->family,
                  "all, or a comma-separated list of ls, jacobi, kalman, levant, butterworth")
      ->capture_default_str();
  sub->add_option("--budget", args->budget, "differentiator runs per family")
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "seed of the optimiser")->capture_default_str();
  auto* warmup = sub->add_option(
      "--warmup", args->warmup_s,
      "seconds at the start not scored (default: a quarter of the record, at most 600 samples); "
      "also the largest window tried");
  sub->add_flag("--json", args->json, "print the result as JSON");
  sub->callback([args, warmup] { RunTune(*args, warmup->count() > 0); });
});

}  // namespace
}  // namespace derivlab::cli

// derivlab compare: the causal benchmark of the differentiator families (analysis::RunCompare):
// test signals with exact derivatives, noise, every family tuned with the same budget on seed 0
// and scored on seeds 1..K. This file checks the flags and writes the files.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli_families.h"
#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/compare.h"

namespace derivlab::cli {
namespace {

struct CompareArgs {
  std::string out;
  std::string signals = "sines,triangle,logistic,lorenz,chen,pendulum";
  std::string ts = "0.001,0.01";
  std::string noise = "0.001,0.01,0.1";
  std::string kinds = "gaussian,quantised";
  std::string family = "all";
  int seeds = 5;
  int budget = 60;
  int deriv = 1;
  bool no_plot = false;
};

analysis::CompareSpec Spec(const CompareArgs& a) {
  analysis::CompareSpec spec;
  spec.signals = flags::ParseList("--signals", a.signals);
  const auto& known = analysis::CompareSignalNames();
  for (const std::string& s : spec.signals) {
    if (std::find(known.begin(), known.end(), s) == known.end()) {
      throw UsageError("--signals " + a.signals + ": '" + s +
                       "' is not sines, triangle, logistic, lorenz, chen or pendulum");
    }
  }
  spec.ts_s = flags::ParseDoubleList("--ts", a.ts);
  for (double t : spec.ts_s) {
    if (!std::isfinite(t) || t <= 0.0 || t > 0.05) {
      throw UsageError("--ts " + a.ts + ": " + flags::Num(t) + " is outside (0, 0.05] seconds");
    }
  }
  spec.noise = flags::ParseDoubleList("--noise", a.noise);
  for (double n : spec.noise) {
    if (!std::isfinite(n) || n <= 0.0) {
      throw UsageError("--noise " + a.noise + ": " + flags::Num(n) +
                       " is not a positive fraction of the signal's std");
    }
  }
  spec.kinds.clear();
  for (const std::string& k : flags::ParseList("--noise-kind", a.kinds)) {
    if (k == "gaussian") {
      spec.kinds.push_back(analysis::NoiseKind::kGaussian);
    } else if (k == "quantised" || k == "quantized") {
      spec.kinds.push_back(analysis::NoiseKind::kQuantised);
    } else {
      throw UsageError("--noise-kind " + a.kinds + ": '" + k + "' is not gaussian or quantised");
    }
  }
  spec.families = ParseFamilies("--family", a.family);
  if (a.seeds < 1) throw UsageError("--seeds " + std::to_string(a.seeds) + " is below 1");
  if (a.budget < 4) throw UsageError("--budget " + std::to_string(a.budget) + " is below 4");
  if (a.deriv < 1 || a.deriv > 2) {
    throw UsageError("--deriv " + std::to_string(a.deriv) + " is outside 1..2");
  }
  spec.seeds = a.seeds;
  spec.budget = a.budget;
  spec.deriv = a.deriv;
  flags::Refused("--deriv " + std::to_string(a.deriv), [&] {
    spec.Validate();
    return 0;
  });
  return spec;
}

void RunCompareCommand(const CompareArgs& a) {
  const analysis::CompareSpec spec = Spec(a);
  const std::filesystem::path dir(a.out);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--out " + a.out + ": cannot create (" + ec.message() + ")");
  const std::size_t cells = spec.signals.size() * spec.ts_s.size() * spec.noise.size() *
                            spec.kinds.size();
  std::fprintf(stderr,
               "compare: %zu cells x %zu families, %d runs per family to tune (seed 0), scored "
               "on seeds 1..%d\n",
               cells, spec.families.size(), spec.budget, spec.seeds);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<analysis::CompareRow> rows = analysis::RunCompare(
      spec, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const std::filesystem::path csv = dir / "compare.csv";
  const std::filesystem::path md = dir / "compare.md";
  const std::filesystem::path png = dir / "winner.png";
  analysis::WriteCompareCsv(csv, rows);
  const std::string table = analysis::CompareMarkdown(rows);
  {
    std::ofstream f(md);
    f << "RMSE of the tuned causal estimate of derivative " << spec.deriv
      << " (mean over seeds 1.." << spec.seeds << "; tuned on seed 0 with " << spec.budget
      << " runs per family); the smallest in bold.\n\n"
      << table;
    if (!f) throw std::runtime_error("writing " + md.string() + " failed");
  }
  std::string plot_error;
  if (!a.no_plot) {
    try {
      analysis::WriteWinnerPng(png, rows);
    } catch (const std::exception& e) {
      plot_error = e.what();
    }
  }
  std::cout << table;
  std::printf("compare took %.1f s; wrote %s, %s%s\n", took, csv.string().c_str(),
              md.string().c_str(),
              !a.no_plot && plot_error.empty() ? (" and " + png.string()).c_str() : "");
  if (!plot_error.empty()) {
    std::fprintf(stderr, "error: %s\n", plot_error.c_str());
    SetExitCode(1);
  }
}

const bool kRegistered = RegisterCommand("compare", [](CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* sub = app.add_subcommand(
      "compare",
      "Causal benchmark of the differentiator families on test signals with exact derivatives: "
      "each family tuned with the same optimiser and budget on seed 0, scored on seeds 1..K "
      "(RMSE, delay, error correlation R^2, total variation, ns per sample); writes "
      "DIR/compare.csv, DIR/compare.md and DIR/winner.png");
  sub->add_option("--out", args->out, "output directory")->required();
  sub->add_option("--signals", args->signals,
                  "comma-separated: sines, triangle, logistic, lorenz, chen, pendulum")
      ->capture_default_str();
  sub->add_option("--ts", args->ts, "comma-separated sampling times in seconds")
      ->capture_default_str();
  sub->add_option("--noise", args->noise, "comma-separated noise std as fractions of the signal's std")
      ->capture_default_str();
  sub->add_option("--noise-kind", args->kinds, "comma-separated: gaussian, quantised")
      ->capture_default_str();
  sub->add_option("--family", args->family,
                  "all, or a comma-separated list of ls, jacobi, kalman, levant, butterworth")
      ->capture_default_str();
  sub->add_option("--seeds", args->seeds, "scoring seeds K (1..K)")->capture_default_str();
  sub->add_option("--budget", args->budget, "differentiator runs per family to tune")
      ->capture_default_str();
  sub->add_option("--deriv", args->deriv, "derivative J (1 or 2; triangle: 1)")
      ->capture_default_str();
  sub->add_flag("--no-plot", args->no_plot, "do not draw winner.png");
  sub->callback([args] { RunCompareCommand(*args); });
});

}  // namespace
}  // namespace derivlab::cli

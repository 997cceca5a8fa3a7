// derivlab montecarlo: empirical variance of the estimate under white Gaussian noise against
// the theory (Σh²σ², eq. (7)/(14)) and the Cramér-Rao bound (eq. (17)).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/montecarlo.h"

namespace derivlab::cli {
namespace {

struct MonteCarloArgs {
  flags::DesignOptions design;
  double sigma = 0.01;
  std::int64_t trials = 20000;
  std::uint64_t seed = 1;
  std::string progress = "auto";
  bool json = false;
};

// A progress bar on stderr. On a terminal it redraws one line; otherwise (CI logs) it prints
// nothing unless the run turns out to be long (> 3 s), and then a plain line every 10 %.
class ProgressBar {
 public:
  explicit ProgressBar(const std::string& mode) {
    if (mode == "never") {
      enabled_ = false;
    } else {
      tty_ = mode == "always" ? true : isatty(STDERR_FILENO) == 1;
    }
    start_ = std::chrono::steady_clock::now();
  }
  void operator()(std::int64_t done, std::int64_t total) {
    if (!enabled_) return;
    const double frac = static_cast<double>(done) / static_cast<double>(total);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (tty_) {
      const int width = 40;
      const int filled = static_cast<int>(frac * width);
      std::fprintf(stderr, "\r[%.*s%*s] %3.0f%%  %lld/%lld trials  %.1f s", filled,
                   "########################################", width - filled, "", frac * 100,
                   static_cast<long long>(done), static_cast<long long>(total), elapsed);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (elapsed > 3.0 && frac * 10 >= next_decile_) {
      std::fprintf(stderr, "montecarlo: %lld/%lld trials (%.0f%%), %.1f s\n",
                   static_cast<long long>(done), static_cast<long long>(total), frac * 100,
                   elapsed);
      next_decile_ = static_cast<int>(frac * 10) + 1;
    }
  }

 private:
  bool enabled_ = true;
  bool tty_ = false;
  int next_decile_ = 1;
  std::chrono::steady_clock::time_point start_;
};

void RunMonteCarlo(const MonteCarloArgs& a) {
  analysis::MonteCarloSpec spec;
  spec.design = a.design.Spec();
  flags::RequirePositive("--sigma", a.sigma);
  if (a.trials < 2) {
    throw UsageError("--trials " + std::to_string(a.trials) + " must be at least 2");
  }
  if (a.progress != "auto" && a.progress != "always" && a.progress != "never") {
    throw UsageError("--progress " + a.progress + " is not auto, always or never");
  }
  spec.sigma = a.sigma;
  spec.trials = a.trials;
  spec.seed = a.seed;
  flags::Refused("design refused", [&] {
    spec.Validate();
    return 0;
  });
  ProgressBar bar(a.progress);
  const analysis::MonteCarloResult r =
      analysis::RunMonteCarlo(spec, [&bar](std::int64_t d, std::int64_t t) { bar(d, t); });

  if (a.json) {
    nlohmann::json j;
    j["n"] = spec.design.n;
    j["ts"] = spec.design.ts_s;
    j["deriv"] = spec.design.deriv;
    j["order"] = spec.design.order;
    j["at"] = spec.design.at.ToString();
    j["sigma"] = spec.sigma;
    j["trials"] = r.trials;
    j["seed"] = spec.seed;
    j["empirical_variance"] = r.empirical_variance;
    j["predicted_variance"] = r.predicted_variance;
    j["crb_variance"] = r.crb_variance;
    j["ratio"] = r.ratio;
    j["ratio_std"] = r.ratio_std;
    j["mean_error"] = r.mean_error;
    j["mean_error_std"] = r.mean_error_std;
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("Monte Carlo: %lld noisy windows, white Gaussian noise sigma = %g, seed %llu\n",
              static_cast<long long>(r.trials), spec.sigma,
              static_cast<unsigned long long>(spec.seed));
  std::printf("  signal: x(t) = sum_k c_k (t/T)^k, k = 0..M, c = (1, -0.7, 0.4, -0.3, 0.2, -0.1, "
              "0.05)\n");
  std::printf("  estimator: j = %d, M = %d, n = %d, Ts = %g s, T = %g s, at %s\n",
              spec.design.deriv, spec.design.order, spec.design.n, spec.design.ts_s,
              spec.design.window_s(), spec.design.at.ToString().c_str());
  std::printf("  empirical variance   %.6g\n", r.empirical_variance);
  std::printf("  predicted variance   %.6g   (sum h^2 sigma^2, eq. (7)/(14))\n",
              r.predicted_variance);
  std::printf("  CRB variance         %.6g   (eq. (17))\n", r.crb_variance);
  std::printf("  ratio emp./pred.     %.4f +- %.4f (1 standard error)\n", r.ratio, r.ratio_std);
  std::printf("  mean error           %.3g +- %.3g (bias; 0 expected)\n", r.mean_error,
              r.mean_error_std);
}

const bool kRegistered = RegisterCommand("montecarlo", [](CLI::App& app) {
  auto args = std::make_shared<MonteCarloArgs>();
  CLI::App* sub = app.add_subcommand(
      "montecarlo",
      "Check the noise theory: empirical variance of the estimate of a known polynomial plus "
      "white Gaussian noise against sum h^2 sigma^2 and the CRB");
  args->design.Add(sub);
  sub->add_option("--sigma", args->sigma, "noise standard deviation")->capture_default_str();
  sub->add_option("--trials", args->trials, "number of noisy windows K")->capture_default_str();
  sub->add_option("--seed", args->seed, "seed of the noise generator (std::mt19937_64)")
      ->capture_default_str();
  sub->add_option("--progress", args->progress,
                  "progress bar on stderr: auto (on a terminal, or for runs over 3 s), always, "
                  "never")
      ->capture_default_str();
  sub->add_flag("--json", args->json,
                "print one JSON object (empirical_variance, predicted_variance, crb_variance, "
                "ratio, ...)");
  sub->callback([args] { RunMonteCarlo(*args); });
});

}  // namespace
}  // namespace derivlab::cli

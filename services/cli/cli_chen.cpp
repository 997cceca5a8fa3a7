// derivlab chen: the paper's Fig. 1/2 study (analysis::RunChenStudy): Chen's oscillator, the
// J-th derivative of x1 estimated online with each order M, the predicted and the measured
// delay, the RMS error. This file checks the flags and prints.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/chen_study.h"

namespace derivlab::cli {
namespace {

struct ChenArgs {
  int deriv = 1;
  std::string orders = "1,2";
  double ts_s = 0.001;
  double window_s = 0.05;
  double duration_s = 3.0;
  std::string out = "out";
  double noise = 0.0;
  std::uint64_t seed = 1;
  bool no_plot = false;
  bool json = false;
};

void RunChen(const ChenArgs& a) {
  if (a.deriv < 0 || a.deriv > kChenMaxDeriv) {
    throw UsageError("--deriv " + std::to_string(a.deriv) + " is outside 0.." +
                     std::to_string(kChenMaxDeriv) + " (the derivatives of x1 known exactly)");
  }
  analysis::ChenStudySpec spec;
  spec.deriv = a.deriv;
  spec.orders = flags::ParseIntList("--orders", a.orders);
  for (int m : spec.orders) flags::RequireDerivOrder(a.deriv, m, "--orders");
  flags::RequirePositive("--ts", a.ts_s, "seconds");
  flags::RequirePositive("--duration", a.duration_s, "seconds");
  if (!std::isfinite(a.noise) || a.noise < 0.0) {
    throw UsageError("--noise " + flags::Num(a.noise) + " must be a noise std >= 0");
  }
  const int n = flags::WindowSamples(a.window_s, a.ts_s);
  if (a.window_s >= a.duration_s) {
    throw UsageError("--window " + flags::Num(a.window_s) + " must be shorter than --duration " +
                     flags::Num(a.duration_s));
  }
  if (a.duration_s / a.ts_s > analysis::kChenStudyMaxSamples) {
    throw UsageError("--duration " + flags::Num(a.duration_s) + " at --ts " + flags::Num(a.ts_s) +
                     " is " + flags::Num(a.duration_s / a.ts_s) +
                     " samples, more than the 10^7 this study keeps in memory");
  }
  spec.ts_s = a.ts_s;
  spec.window_s = a.window_s;
  spec.duration_s = a.duration_s;
  spec.noise_std = a.noise;
  spec.seed = a.seed;
  const std::size_t min_samples = analysis::ChenStudyMinSamples(n);
  if (std::round(a.duration_s / a.ts_s) + 1.0 < static_cast<double>(min_samples)) {
    throw UsageError("--duration " + flags::Num(a.duration_s) +
                     " is too short to measure the delay of a " + flags::Num(a.window_s) +
                     " s window (need more than " + std::to_string(min_samples) + " samples)");
  }
  const analysis::ChenStudyResult r = flags::Refused("--duration " + flags::Num(a.duration_s),
                                                     [&] { return analysis::RunChenStudy(spec); });

  const std::filesystem::path dir(a.out);
  const std::string stem = "chen_d" + std::to_string(a.deriv);
  const std::filesystem::path csv = dir / (stem + ".csv");
  const std::filesystem::path png = dir / (stem + ".png");
  analysis::WriteChenStudyCsv(csv, spec, r);
  std::string plot_error;
  if (!a.no_plot) {
    try {
      analysis::WriteChenStudyPng(png, spec, r);
    } catch (const std::exception& e) {
      plot_error = e.what();
    }
  }
  const bool wrote_png = !a.no_plot && plot_error.empty();

  if (a.json) {
    nlohmann::json j;
    j["deriv"] = a.deriv;
    j["ts"] = a.ts_s;
    j["window_s"] = a.window_s;
    j["n"] = r.n;
    j["duration_s"] = a.duration_s;
    j["samples"] = r.samples();
    j["noise"] = a.noise;
    j["csv"] = csv.string();
    j["png"] = wrote_png ? png.string() : "";
    for (const auto& o : r.orders) {
      j["orders"].push_back({{"order", o.order},
                             {"predicted_delay_s", o.predicted_delay_s},
                             {"measured_delay_s", o.measured.delay_s},
                             {"measured_delay_samples", o.measured.delay_samples},
                             {"delay_at_search_edge", o.measured.at_edge},
                             {"rms_error", o.measured.rms_error},
                             {"rms_error_aligned", o.measured.rms_error_aligned},
                             {"compared_samples", o.measured.samples}});
    }
    std::cout << j.dump(2) << "\n";
  } else {
    const ChenParams& p = spec.params;
    std::printf("Chen's oscillator (a = %g, b = %g, c = %g, x(0) = (%g, %g, %g)), %zu samples "
                "over %g s\n",
                p.a, p.b, p.c, p.x0[0], p.x0[1], p.x0[2], r.samples(), a.duration_s);
    std::printf("estimating derivative %d of x1 online: Ts = %g s, T = %g s (n = %d)%s\n",
                a.deriv, a.ts_s, a.window_s, r.n,
                a.noise > 0.0 ? (", noise std " + flags::Num(a.noise)).c_str() : ", no noise");
    std::printf("\n  order   predicted delay   measured delay           RMS error   RMS error\n");
    std::printf("                      [ms]             [ms]  [samples]              aligned\n");
    for (const auto& o : r.orders) {
      std::printf("  M = %d  %16.3f %16.3f %10.2f %11.4g %11.4g%s\n", o.order,
                  o.predicted_delay_s * 1e3, o.measured.delay_s * 1e3, o.measured.delay_samples,
                  o.measured.rms_error, o.measured.rms_error_aligned,
                  o.measured.at_edge ? "  (at the edge of the +-T search)" : "");
    }
    std::printf("\nmeasured delay: the shift that best aligns estimate and truth (least squares "
                "over whole-sample shifts, parabolic refinement)\n");
    std::printf("wrote %s%s\n", csv.string().c_str(), wrote_png ? (" and " + png.string()).c_str() : "");
  }
  if (!plot_error.empty()) {
    std::fprintf(stderr, "error: %s\n", plot_error.c_str());
    SetExitCode(1);
  }
}

const bool kRegistered = RegisterCommand("chen", [](CLI::App& app) {
  auto args = std::make_shared<ChenArgs>();
  CLI::App* sub = app.add_subcommand(
      "chen",
      "Chen's oscillator study (paper Fig. 1/2): estimate the J-th derivative of x1 with each "
      "order, print predicted and measured delay and RMS error, write DIR/chen_d{J}.csv/.png. "
      "Fig. 2: --deriv 2 --orders 2,3 --ts 0.0005 --window 0.03");
  sub->add_option("--deriv", args->deriv, "derivative J of x1 (0..3)")->capture_default_str();
  sub->add_option("--orders", args->orders, "comma-separated polynomial orders M >= J")
      ->capture_default_str();
  sub->add_option("--ts", args->ts_s, "sampling time in seconds")->capture_default_str();
  sub->add_option("--window", args->window_s, "window length T in seconds")
      ->capture_default_str();
  sub->add_option("--duration", args->duration_s, "simulated time in seconds")
      ->capture_default_str();
  sub->add_option("--out", args->out, "output directory")->capture_default_str();
  sub->add_option("--noise", args->noise, "std of white Gaussian noise added to x1 (default 0)");
  sub->add_option("--seed", args->seed, "seed of the noise")->capture_default_str();
  sub->add_flag("--no-plot", args->no_plot, "write the CSV only (no gnuplot)");
  sub->add_flag("--json", args->json, "print the per-order results as one JSON object");
  sub->callback([args] { RunChen(*args); });
});

}  // namespace
}  // namespace derivlab::cli

// derivlab chen: the paper's Fig. 1/2 study. Chen's oscillator, the J-th derivative of x1
// estimated online with each order M, the predicted and the measured delay, the RMS error.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/delay.h"
#include "derivlab/chen/chen.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/plot/plot.h"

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

struct OrderResult {
  int order = 0;
  double predicted_delay_s = 0.0;
  analysis::DelayMeasurement measured;
  std::vector<double> estimate;
};

void RunChen(const ChenArgs& a) {
  if (a.deriv < 0 || a.deriv > kChenMaxDeriv) {
    throw UsageError("--deriv " + std::to_string(a.deriv) + " is outside 0.." +
                     std::to_string(kChenMaxDeriv) + " (the derivatives of x1 known exactly)");
  }
  const std::vector<int> orders = flags::ParseIntList("--orders", a.orders);
  for (int m : orders) flags::RequireDerivOrder(a.deriv, m, "--orders");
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
  if (a.duration_s / a.ts_s > 1e7) {
    throw UsageError("--duration " + flags::Num(a.duration_s) + " at --ts " + flags::Num(a.ts_s) +
                     " is " + flags::Num(a.duration_s / a.ts_s) +
                     " samples, more than the 10^7 this study keeps in memory");
  }
  const ChenParams params;
  const std::vector<ChenSample> sim = flags::Refused("--duration " + flags::Num(a.duration_s),
                                                     [&] { return SimulateChen(params, a.ts_s, a.duration_s); });
  const std::size_t count = sim.size();
  std::vector<double> t(count), x1(count), truth(count), measured(count);
  std::mt19937_64 rng(a.seed);
  std::normal_distribution<double> noise(0.0, a.noise > 0.0 ? a.noise : 1.0);
  for (std::size_t k = 0; k < count; ++k) {
    t[k] = sim[k].t_s;
    x1[k] = sim[k].x1;
    truth[k] = sim[k].Derivative(a.deriv);
    measured[k] = x1[k] + (a.noise > 0.0 ? noise(rng) : 0.0);
  }
  // The delay search covers ±one window: M = j lags T/2, higher orders less.
  const int max_shift = n;
  if (count < static_cast<std::size_t>(n + 4 * max_shift + 3)) {
    throw UsageError("--duration " + flags::Num(a.duration_s) +
                     " is too short to measure the delay of a " + flags::Num(a.window_s) +
                     " s window (need more than " + std::to_string(n + 4 * max_shift + 3) +
                     " samples)");
  }

  std::vector<OrderResult> results;
  for (int m : orders) {
    OrderResult r;
    r.order = m;
    estimator::StreamConfig cfg;
    cfg.order = m;
    cfg.n = n;
    cfg.ts_s = a.ts_s;
    r.predicted_delay_s = estimator::Design(cfg.AsDesign(a.deriv)).DelayS();
    // The online estimator, one sample at a time, as a controller would run it.
    estimator::StreamingEstimator stream(cfg);
    r.estimate.assign(count, NAN);
    for (std::size_t k = 0; k < count; ++k) {
      const estimator::Estimate& e = stream.Update(t[k], measured[k]);
      if (e.ready()) r.estimate[k] = e.d[a.deriv];
    }
    r.measured = analysis::MeasureDelay(truth, r.estimate, a.ts_s, max_shift);
    results.push_back(std::move(r));
  }

  // CSV beside the plot: t,x1,truth,M1,M2,...
  const std::filesystem::path dir(a.out);
  const std::string stem = "chen_d" + std::to_string(a.deriv);
  const std::filesystem::path csv = dir / (stem + ".csv");
  const std::filesystem::path png = dir / (stem + ".png");
  std::vector<std::string> names{"t", "x1", "truth"};
  std::vector<const std::vector<double>*> columns{&t, &x1, &truth};
  if (a.noise > 0.0) {
    names.push_back("y");
    columns.push_back(&measured);
  }
  for (const auto& r : results) {
    names.push_back("M" + std::to_string(r.order));
    columns.push_back(&r.estimate);
  }
  plot::WriteCsv(csv, names, columns);

  std::string plot_error;
  if (!a.no_plot) {
    const std::string dname = a.deriv == 0 ? "x_1" : a.deriv == 1 ? "dx_1/dt"
                                                   : "d^" + std::to_string(a.deriv) + "x_1/dt^" +
                                                         std::to_string(a.deriv);
    plot::Figure fig;
    char title[256];
    std::snprintf(title, sizeof title,
                  "Chen's oscillator: true %s and its least-squares estimates (Ts = %g s, T = %g s)",
                  dname.c_str(), a.ts_s, a.window_s);
    fig.title = title;
    plot::Panel values{"true " + dname + " and estimates", "t [s]", dname, {}};
    values.series.push_back({"true", t, truth, false});
    plot::Panel errors{"estimate - true", "t [s]", "error", {}};
    // The zero line first, so each order keeps its colour in both panels.
    errors.series.push_back({"true (zero error)", t, std::vector<double>(count, 0.0), false});
    for (const auto& r : results) {
      char label[96];
      std::snprintf(label, sizeof label, "M = %d (delay %.1f ms)", r.order,
                    r.measured.delay_s * 1e3);
      values.series.push_back({label, t, r.estimate, false});
      std::vector<double> err(count);
      for (std::size_t k = 0; k < count; ++k) err[k] = r.estimate[k] - truth[k];
      errors.series.push_back({"M = " + std::to_string(r.order), t, err, false});
    }
    fig.panels = {values, errors};
    fig.height_px_per_panel = 450;
    try {
      plot::WritePng(png, fig);
    } catch (const std::exception& e) {
      plot_error = e.what();
    }
  }

  if (a.json) {
    nlohmann::json j;
    j["deriv"] = a.deriv;
    j["ts"] = a.ts_s;
    j["window_s"] = a.window_s;
    j["n"] = n;
    j["duration_s"] = a.duration_s;
    j["samples"] = count;
    j["noise"] = a.noise;
    j["csv"] = csv.string();
    j["png"] = (a.no_plot || !plot_error.empty()) ? "" : png.string();
    for (const auto& r : results) {
      j["orders"].push_back({{"order", r.order},
                             {"predicted_delay_s", r.predicted_delay_s},
                             {"measured_delay_s", r.measured.delay_s},
                             {"measured_delay_samples", r.measured.delay_samples},
                             {"delay_at_search_edge", r.measured.at_edge},
                             {"rms_error", r.measured.rms_error},
                             {"rms_error_aligned", r.measured.rms_error_aligned},
                             {"compared_samples", r.measured.samples}});
    }
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("Chen's oscillator (a = %g, b = %g, c = %g, x(0) = (%g, %g, %g)), %zu samples "
                "over %g s\n",
                params.a, params.b, params.c, params.x0[0], params.x0[1], params.x0[2], count,
                a.duration_s);
    std::printf("estimating derivative %d of x1 online: Ts = %g s, T = %g s (n = %d)%s\n",
                a.deriv, a.ts_s, a.window_s, n,
                a.noise > 0.0 ? (", noise std " + flags::Num(a.noise)).c_str() : ", no noise");
    std::printf("\n  order   predicted delay   measured delay           RMS error   RMS error\n");
    std::printf("                      [ms]             [ms]  [samples]              aligned\n");
    for (const auto& r : results) {
      std::printf("  M = %d  %16.3f %16.3f %10.2f %11.4g %11.4g%s\n", r.order,
                  r.predicted_delay_s * 1e3, r.measured.delay_s * 1e3, r.measured.delay_samples,
                  r.measured.rms_error, r.measured.rms_error_aligned,
                  r.measured.at_edge ? "  (at the edge of the +-T search)" : "");
    }
    std::printf("\nmeasured delay: the shift that best aligns estimate and truth (least squares "
                "over whole-sample shifts, parabolic refinement)\n");
    std::printf("wrote %s%s\n", csv.string().c_str(),
                (a.no_plot || !plot_error.empty()) ? "" : (" and " + png.string()).c_str());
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

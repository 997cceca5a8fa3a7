// derivlab design: the weights and the theory (gains, CRB, delay, noise) of one estimator, or
// with --auto the design assistant (cli_design_auto.cpp).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_design_auto.h"
#include "cli_flags.h"
#include "command.h"
#include "derivlab/estimator/design.h"

namespace derivlab::cli {
namespace {

struct DesignArgs {
  flags::DesignOptions design;
  double sigma = NAN;
  bool weights = false;
  bool json = false;
  AutoDesignArgs automatic;
};

void RunDesign(const DesignArgs& a, bool sigma_given) {
  const estimator::DesignSpec spec = a.design.Spec();
  if (sigma_given && (!std::isfinite(a.sigma) || a.sigma < 0.0)) {
    throw UsageError("--sigma " + flags::Num(a.sigma) + " must be a noise std >= 0");
  }
  const estimator::Design design = flags::Refused("design refused", [&] { return estimator::Design(spec); });

  if (a.json) {
    nlohmann::json j;
    j["n"] = spec.n;
    j["samples"] = spec.n + 1;
    j["ts"] = spec.ts_s;
    j["window_s"] = spec.window_s();
    j["deriv"] = spec.deriv;
    j["order"] = spec.order;
    j["at"] = spec.at.ToString();
    j["eval_offset_s"] = spec.at.OffsetIn(spec.window_s());
    j["noise_gain_exact"] = design.NoiseGainExact();
    j["noise_gain_approx"] = design.NoiseGainApprox();
    j["crb_gain"] = design.CrbGain();
    j["delay_s"] = design.DelayS();
    j["bias_per_unit"] = design.BiasPerUnit();
    if (sigma_given) {
      j["sigma"] = a.sigma;
      j["predicted_std"] = design.PredictedStd(a.sigma);
    }
    if (a.weights) j["weights"] = design.weights();
    std::cout << j.dump(2) << "\n";
    return;
  }

  std::printf("least-squares estimator of derivative j = %d with a polynomial of order M = %d\n",
              spec.deriv, spec.order);
  std::printf("  window            n = %d intervals (%d samples), Ts = %g s, T = %g s\n", spec.n,
              spec.n + 1, spec.ts_s, spec.window_s());
  std::printf("  evaluated at      %s (%g s after the oldest sample)\n",
              spec.at.ToString().c_str(), spec.at.OffsetIn(spec.window_s()));
  std::printf("  noise gain exact  %.6g   Var/sigma^2 = sum h^2, eq. (7)/(14)\n",
              design.NoiseGainExact());
  std::printf("  noise gain approx %.6g   Hilbert-matrix inverse, eq. (28)\n",
              design.NoiseGainApprox());
  std::printf("  CRB gain          %.6g   Cramer-Rao bound / sigma^2, eq. (17)\n",
              design.CrbGain());
  std::printf("  predicted delay   %.6g s   for a signal of degree j+1 (Section III)\n",
              design.DelayS());
  std::printf("  bias per unit     %.6g    estimate - truth per unit of x^(M+1)\n",
              design.BiasPerUnit());
  if (sigma_given) {
    std::printf("  predicted std     %.6g   for noise std sigma = %g\n",
                design.PredictedStd(a.sigma), a.sigma);
  }
  if (a.weights) {
    std::printf("weights h (oldest sample first): i, t - t_oldest [s], h_i\n");
    const auto& h = design.weights();
    for (std::size_t i = 0; i < h.size(); ++i) {
      std::printf("%6zu %12.6g %.17g\n", i, static_cast<double>(i) * spec.ts_s, h[i]);
    }
  }
}

const bool kRegistered = RegisterCommand("design", [](CLI::App& app) {
  auto args = std::make_shared<DesignArgs>();
  CLI::App* sub = app.add_subcommand(
      "design", "Design an estimator: its gains, CRB, delay and weights (paper Section II-III)");
  args->design.Add(sub);
  auto* sigma = sub->add_option("--sigma", args->sigma,
                                "sensor noise std; prints the predicted std of the estimate");
  sub->add_flag("--weights", args->weights, "also print the FIR weights, oldest first");
  sub->add_flag("--json", args->json,
                "print one JSON object (n, ts, window_s, deriv, order, noise_gain_exact, "
                "noise_gain_approx, crb_gain, delay_s[, weights])");
  args->automatic.Add(sub);
  sub->callback([args, sigma, sub] {
    if (args->automatic.enabled) {
      RunAutoDesign(args->automatic, *sub, args->design.deriv, args->design.ts_s, args->sigma,
                    args->json);
      return;
    }
    const std::string needs_auto = args->automatic.GivenWithoutAuto();
    if (!needs_auto.empty()) throw UsageError(needs_auto + " needs --auto");
    RunDesign(*args, sigma->count() > 0);
  });
});

}  // namespace
}  // namespace derivlab::cli

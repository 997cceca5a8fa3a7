#include "derivlab/analysis/montecarlo.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace derivlab::analysis {
namespace {
constexpr double kCoefficients[estimator::kMaxOrder + 1] = {1.0, -0.7, 0.4, -0.3, 0.2, -0.1, 0.05};
}  // namespace

void MonteCarloSpec::Validate() const {
  design.Validate();
  if (!(sigma > 0.0) || !std::isfinite(sigma)) {
    throw std::invalid_argument("sigma " + std::to_string(sigma) + " must be positive");
  }
  if (trials < 2) {
    throw std::invalid_argument("trials " + std::to_string(trials) + " must be at least 2");
  }
}

double TestPolynomial(double t_s, int deriv, int order, double window_s) {
  double sum = 0.0;
  for (int k = deriv; k <= order && k <= estimator::kMaxOrder; ++k) {
    double falling = 1.0;  // k!/(k−j)!
    for (int i = 0; i < deriv; ++i) falling *= k - i;
    sum += kCoefficients[k] * falling * std::pow(t_s, k - deriv) / std::pow(window_s, k);
  }
  return sum;
}

MonteCarloResult RunMonteCarlo(const MonteCarloSpec& spec, const ProgressFn& progress) {
  spec.Validate();
  const estimator::Design design(spec.design);
  const estimator::DesignSpec& d = spec.design;
  const double window_s = d.window_s();
  const int samples = d.n + 1;
  std::vector<double> clean(samples), noisy(samples);
  for (int i = 0; i < samples; ++i) {
    clean[i] = TestPolynomial(i * d.ts_s, 0, d.order, window_s);
  }
  const double truth = TestPolynomial(d.at.OffsetIn(window_s), d.deriv, d.order, window_s);

  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, spec.sigma);
  // Welford's running mean and sum of squared deviations of the estimation error.
  double mean = 0.0, m2 = 0.0;
  const std::int64_t report_every = std::max<std::int64_t>(1, spec.trials / 100);
  for (std::int64_t k = 0; k < spec.trials; ++k) {
    for (int i = 0; i < samples; ++i) noisy[i] = clean[i] + noise(rng);
    const double e = design.Apply(noisy) - truth;
    const double delta = e - mean;
    mean += delta / static_cast<double>(k + 1);
    m2 += delta * (e - mean);
    if (progress && ((k + 1) % report_every == 0 || k + 1 == spec.trials)) {
      progress(k + 1, spec.trials);
    }
  }
  MonteCarloResult r;
  r.trials = spec.trials;
  r.empirical_variance = m2 / static_cast<double>(spec.trials - 1);
  const double s2 = spec.sigma * spec.sigma;
  r.predicted_variance = design.NoiseGainExact() * s2;
  r.crb_variance = design.CrbGain() * s2;
  r.ratio = r.empirical_variance / r.predicted_variance;
  r.ratio_std = std::sqrt(2.0 / static_cast<double>(spec.trials - 1));
  r.truth = truth;
  r.mean_error = mean;
  r.mean_error_std = std::sqrt(r.empirical_variance / static_cast<double>(spec.trials));
  return r;
}

}  // namespace derivlab::analysis

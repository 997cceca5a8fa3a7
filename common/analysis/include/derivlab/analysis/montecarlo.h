#pragma once
/// @file
/// Monte Carlo check of the estimator's noise theory (paper Section II): the empirical variance
/// of the estimate under white Gaussian noise against the predicted Σh²·σ² (eq. (7), (14)) and
/// the Cramér-Rao bound (eq. (16)-(17)).

#include <cstdint>
#include <functional>

#include "derivlab/estimator/design.h"

namespace derivlab::analysis {

/// One Monte Carlo experiment.
struct MonteCarloSpec {
  estimator::DesignSpec design;           ///< the estimator (j, M, n, Ts, evaluation point)
  double sigma = 0.01;         ///< noise standard deviation, > 0
  std::int64_t trials = 20000; ///< independent noisy windows, ≥ 2
  std::uint64_t seed = 1;      ///< seed of the std::mt19937_64 noise generator
  /// Throws std::invalid_argument naming the field and value (and the design's own errors).
  void Validate() const;
};

/// What the experiment measured.
struct MonteCarloResult {
  double empirical_variance = 0.0;  ///< sample variance of the K estimates (K − 1 divisor)
  double predicted_variance = 0.0;  ///< Σh²·σ², eq. (7)/(14)
  double crb_variance = 0.0;        ///< Cramér-Rao bound·σ², eq. (17)
  double ratio = 0.0;               ///< empirical / predicted
  double ratio_std = 0.0;           ///< standard error of `ratio` for Gaussian noise: √(2/(K−1))
  double truth = 0.0;               ///< x^(j) of the test polynomial at the evaluation point
  double mean_error = 0.0;          ///< mean(estimate) − truth (≈ 0: the fit is unbiased)
  double mean_error_std = 0.0;      ///< its standard error, √(empirical_variance / K)
  std::int64_t trials = 0;
};

/// The known test signal: x(t) = Σ_{k=0}^{M} c_k·(t/T)^k on the window t ∈ [0, T] (sample i at
/// t = i·Ts), with c = (1, −0.7, 0.4, −0.3, 0.2, −0.1, 0.05). Its degree is the design's order
/// M, so the least-squares fit reproduces it exactly and the estimate is unbiased: all that is
/// left is noise. Returns x^(deriv)(t_s) for a polynomial of order `order` on a window of
/// `window_s` seconds.
double TestPolynomial(double t_s, int deriv, int order, double window_s);

/// Progress report: trials done so far, of `total`.
using ProgressFn = std::function<void(std::int64_t done, std::int64_t total)>;

/// Runs `spec.trials` independent windows of the test polynomial plus N(0, σ²) noise, estimates
/// x^(j) with the design's FIR weights on each, and compares the spread with the theory.
/// Deterministic for a given seed. `progress` (optional) is called about 100 times.
/// Cost O(trials·n). Throws std::invalid_argument for a bad spec.
MonteCarloResult RunMonteCarlo(const MonteCarloSpec& spec, const ProgressFn& progress = {});

}  // namespace derivlab::analysis

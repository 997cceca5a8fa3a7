#pragma once
/// @file
/// Tuning a differentiator family on a signal whose true derivative is known: one parameter
/// space per family and one optimiser for all of them, with the same number of differentiator
/// runs for each, so that a comparison of tuned families compares the families and not the
/// effort spent on each.
///
/// The optimiser works in the unit cube [0, 1]^d of a family's parameter space (ParamSpace):
/// continuous parameters are mapped log-uniformly (the Jacobi exponents α, β linearly), integer
/// ones by rounding. It evaluates a seeded Latin hypercube of ⌈budget/3⌉ points (at least d+1),
/// then refines the best point by a coordinate pattern search (steps ±h along each axis, h
/// halved after a sweep without improvement, starting at h = 1/4), and, when h falls below
/// 1/256, restarts the pattern search from a fresh uniform point. A point whose rounded
/// parameters were already run (the same ParamsText) is not run again and does not count: every
/// family gets exactly `budget` distinct runs. Deterministic for a seed.
///
/// The cost of a run is the RMSE of the j-th derivative estimate against the truth over the
/// scored samples (index ≥ TruthSignal::first_scored); a run that is not ready (NaN) on any
/// scored sample, or that throws, costs +∞.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "derivlab/estimator/differentiator.h"

namespace derivlab::analysis {

/// A uniformly sampled signal with the true j-th derivative at every sample.
struct TruthSignal {
  std::string name;
  double ts_s = 1e-3;              ///< sampling time (s)
  std::vector<double> t_s;         ///< sample times, ts_s apart
  std::vector<double> y;           ///< the measurement (signal + noise)
  std::vector<double> truth;       ///< x^(j)(t_k), the derivative being estimated
  std::size_t first_scored = 0;    ///< samples before this index are the warm-up
  double noise_std = 0.0;          ///< the measurement noise std when known (0: unknown/none)
  /// Throws std::invalid_argument naming the signal for unequal lengths, fewer than 16 scored
  /// samples, or a ts_s that is not positive and finite.
  void Validate() const;
  std::size_t scored() const { return t_s.size() - first_scored; }
};

/// What a run of a differentiator scored on a TruthSignal (over the scored samples).
struct RunScore {
  double rmse = 0.0;       ///< RMS of estimate − truth; +∞ when not ready on a scored sample
  double delay_s = 0.0;    ///< the time shift that best aligns estimate and truth (MeasureDelay)
  double r2 = 0.0;         ///< ErrorCorrelation(truth, estimate)
  double tv = 0.0;         ///< TotalVariation(estimate)
  double ns_per_sample = 0.0;  ///< wall time of the run / pushed samples
};

/// Pearson's r² between the truth u and the error v − u (PyNumDiff's error_correlation:
/// scipy.stats.linregress(u, v − u).rvalue²): 0 for an error unrelated to the signal, 1 for an
/// error that is a multiple of it (a wrong gain). 0 when either has zero variance. Throws
/// std::invalid_argument for different lengths or fewer than 2 values.
double ErrorCorrelation(std::span<const double> truth, std::span<const double> estimate);

/// Σ_k |x_{k+1} − x_k| / N (PyNumDiff's total_variation, normalised by the length N). Throws
/// std::invalid_argument for an empty x.
double TotalVariation(std::span<const double> x);

/// The j-th derivative estimate (spec.deriv) after every sample of `signal.y`, NaN where the
/// differentiator is not ready. Throws std::invalid_argument for a bad spec.
std::vector<double> RunDifferentiator(const estimator::DifferentiatorSpec& spec,
                                      const TruthSignal& signal);

/// The RMSE over the scored samples: +∞ when an estimate there is not finite.
double ScoredRmse(const TruthSignal& signal, std::span<const double> estimate);

/// Runs `spec` on `signal` and scores it (all of RunScore; the delay searched over shifts up to
/// min(0.5 s, (scored samples − 3)/4), so that MeasureDelay has the samples it needs).
RunScore ScoreRun(const estimator::DifferentiatorSpec& spec, const TruthSignal& signal);

/// One axis of a family's parameter space.
struct ParamAxis {
  std::string name;   ///< "n", "M", "alpha", "log q", ...
  double lo = 0.0;    ///< the value at u = 0
  double hi = 1.0;    ///< the value at u = 1
  bool integer = false;
  bool log = false;   ///< log-uniform between lo and hi (lo, hi > 0)
  /// The value at u ∈ [0, 1] (clamped), rounded to the nearest integer for an integer axis.
  double At(double u) const;
};

/// What the tuner needs to know about the signal to size a family's space.
struct TuneSpec {
  estimator::Family family = estimator::Family::kLeastSquares;
  int deriv = 1;
  int budget = 60;              ///< differentiator runs, ≥ 4
  std::uint64_t seed = 0;
  int max_window = 600;         ///< largest LS/Jacobi window n (samples)
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// A family's parameter space for `spec` on `signal` (the ranges use its ts_s, its std and its
/// noise): LS M ∈ {j, j+1, j+2} × n; Jacobi M, n, α, β ∈ [−0.9, 4]; Kalman r ∈ {j+1, j+2} ×
/// bandwidth ω (q = r_var·ω^(2r), r_var = noise_std² or, unknown, EstimateNoiseVariance); Levant
/// n_L ∈ {j, j+1, j+2} (≤ 5) × ω (L = std(y)·ω^(n_L+1)); Butterworth order 1..6 × cutoff. The
/// bandwidths and the cutoff run log-uniformly from 0.05 Hz to 0.45/Ts.
class ParamSpace {
 public:
  ParamSpace(const TuneSpec& spec, const TruthSignal& signal);
  const std::vector<ParamAxis>& axes() const { return axes_; }
  /// The differentiator at the point u of the unit cube (u.size() == axes().size()).
  estimator::DifferentiatorSpec At(std::span<const double> u) const;
  /// The default differentiator of the family, untuned (the library's DifferentiatorSpec
  /// defaults with deriv and ts_s of the signal; orders raised to j where needed).
  estimator::DifferentiatorSpec Default() const;

 private:
  TuneSpec spec_;
  double ts_s_ = 0.0;
  double y_std_ = 1.0;
  double r_var_ = 1.0;
  std::vector<ParamAxis> axes_;
};

/// The noise variance of a smooth signal sampled densely: Var(Δ²y)/6 (white noise of variance σ²
/// has Var(Δ²v) = 6σ²), at least 1e-24·(1 + Var(y)).
double EstimateNoiseVariance(std::span<const double> y);

/// The tuner's result.
struct TuneResult {
  estimator::DifferentiatorSpec spec;  ///< the best parameters found
  double rmse = 0.0;                   ///< its cost on the tuning signal
  int evaluations = 0;                 ///< differentiator runs spent (== budget)
  std::vector<double> history;         ///< the cost of every run, in order
};

/// Tunes `spec.family` on `signal` (see the file comment). Throws std::invalid_argument for a
/// bad spec or signal.
TuneResult Tune(const TuneSpec& spec, const TruthSignal& signal);

}  // namespace derivlab::analysis

#pragma once
/// @file
/// The measurements the monitor makes on an estimate stream against ground truth:
/// the delay (the sample shift that best aligns estimate and truth, least squares over integer
/// shifts with parabolic sub-sample refinement) and the reference FIR used to measure the noise.

#include <cstdint>
#include <span>
#include <vector>

namespace derivlab::monitor {

/// Weights h (oldest sample first, n+1 of them) of the least-squares polynomial fit of order
/// `order` to n+1 samples spaced `ts_s`, giving the `deriv`-th derivative at `offset_s` seconds
/// after the oldest sample: x̂^(j) = h·y (paper eq. (5), (12)).
///
/// Deliberately independent of derivlab::estimator (QR of a centred, scaled Vandermonde
/// matrix here), so the monitor checks the estimator rather than repeating it.
/// Throws std::invalid_argument unless 0 ≤ deriv ≤ order ≤ 10, n ≥ order, ts_s > 0 and
/// 0 ≤ offset_s ≤ n·ts_s (to rounding).
std::vector<double> LsFirWeights(int n, double ts_s, int order, int deriv, double offset_s);

/// Result of a delay search.
struct ShiftFit {
  bool ok = false;             ///< a minimum inside the search range was found
  bool at_boundary = false;    ///< the smallest cost lies on the edge of the range (not ok)
  double shift_samples = 0.0;  ///< sub-sample shift s*: estimate[k] ≈ truth[k − s*]
  double cost_min = 0.0;       ///< mean squared difference at the best integer shift
  int pairs = 0;               ///< estimate/truth pairs used per shift
};

/// Finds the shift s in [min_shift, max_shift] (samples) minimising the mean of
/// (est[k] − truth[k − s])² over the same set of k for every s, then refines it to sub-sample
/// precision with a parabola through the costs at s*−1, s*, s*+1.
///
/// `est` holds estimates of consecutive source sequence numbers starting at `est_first_seq`,
/// `truth` the true values of consecutive sequence numbers starting at `truth_first_seq`;
/// NaN marks a missing value (the pair is skipped at that shift). Needs at least `min_pairs`
/// common pairs, else ok = false. A positive shift means the estimate lags the truth.
/// `coarse_step` > 1 first evaluates every coarse_step-th shift, then every shift within
/// ±coarse_step of the best one (for smooth signals whose cost has one broad minimum per
/// coarse_step, the same answer at a fraction of the cost).
ShiftFit MeasureShift(std::span<const double> est, std::int64_t est_first_seq,
                      std::span<const double> truth, std::int64_t truth_first_seq,
                      int min_shift, int max_shift, int min_pairs = 100, int coarse_step = 1);

/// Mean and standard deviation accumulated with Welford's update (numerically stable).
class RunningStats {
 public:
  void Add(double x) noexcept;
  std::uint64_t count() const noexcept { return n_; }
  double mean() const noexcept;    ///< NaN when empty
  double stddev() const noexcept;  ///< population std (divides by n); NaN when empty
  double rms() const noexcept;     ///< sqrt(mean of x²); NaN when empty

 private:
  std::uint64_t n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
  double sumsq_ = 0.0;
};

}  // namespace derivlab::monitor

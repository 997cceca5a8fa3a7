#pragma once
/// @file
/// Measuring the delay of an estimate against the truth it estimates (paper Section III): the
/// time shift that best aligns the two signals.

#include <span>

namespace derivlab::analysis {

/// The result of aligning an estimate with the truth.
struct DelayMeasurement {
  /// Measured delay (s): estimate(t) ≈ truth(t − delay_s). Positive means the estimate lags.
  double delay_s = 0.0;
  /// The same delay in samples (sub-sample, from the parabolic refinement).
  double delay_samples = 0.0;
  /// The best integer shift (samples) before refinement.
  int best_shift = 0;
  /// True when the best integer shift is at the edge of the searched range (the refinement is
  /// then not possible and the true delay may be outside the range).
  bool at_edge = false;
  /// RMS of estimate − truth over the compared samples, without any shift.
  double rms_error = 0.0;
  /// RMS of estimate(t) − truth(t − best_shift·Ts), the error that is left once aligned.
  double rms_error_aligned = 0.0;
  /// Samples compared (the same set for every shift).
  int samples = 0;
};

/// Finds the shift s (in samples, −max_shift ≤ s ≤ max_shift) that minimises the mean squared
/// difference Σ_k (estimate[k] − truth[k − s])² over one fixed set of indices k (where the
/// estimate and every shifted truth are finite), then refines it to a sub-sample delay by
/// fitting a parabola through the costs at s−1, s, s+1. Both signals are sampled at the same
/// uniform instants, `ts_s` apart; NaN entries (e.g. an estimate that is not ready yet) are
/// skipped. Throws std::invalid_argument for different lengths, ts_s ≤ 0, max_shift < 1, or
/// fewer than 2·max_shift + 3 comparable samples.
DelayMeasurement MeasureDelay(std::span<const double> truth, std::span<const double> estimate,
                              double ts_s, int max_shift);

}  // namespace derivlab::analysis

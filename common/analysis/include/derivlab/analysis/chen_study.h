#pragma once
/// @file
/// The paper's Fig. 1/2 study (Section V-A): Chen's oscillator sampled every Ts, the j-th
/// derivative of x1 estimated online with each polynomial order M, and each estimate's delay
/// and RMS error measured against the analytic truth. Theorem 1 predicts a delay of T/2 for
/// M = j and none for M = j + 1.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "derivlab/analysis/delay.h"
#include "derivlab/chen/chen.h"

namespace derivlab::analysis {

/// More samples than this are not kept in memory by one study.
inline constexpr double kChenStudyMaxSamples = 1e7;

/// One study.
struct ChenStudySpec {
  int deriv = 1;                    ///< j, the derivative of x1, 0..kChenMaxDeriv
  std::vector<int> orders{1, 2};    ///< the orders M ≥ j to compare, at least one
  double ts_s = 0.001;              ///< sampling time Ts (s), > 0
  double window_s = 0.05;           ///< window T (s): a whole number of Ts, shorter than duration_s
  double duration_s = 3.0;          ///< simulated time (s): a whole number of Ts
  double noise_std = 0.0;           ///< std of white Gaussian noise added to x1 (0: none)
  std::uint64_t seed = 1;           ///< seed of the std::mt19937_64 noise generator
  ChenParams params;                ///< the oscillator (the paper's by default)

  /// n = T/Ts; throws std::invalid_argument when the window is not a whole number of Ts.
  int WindowSamples() const;
  /// Throws std::invalid_argument naming the field and value: j outside 0..kChenMaxDeriv, an
  /// order the estimator cannot design, Ts, T or duration not positive, T ≥ duration, more than
  /// kChenStudyMaxSamples samples, negative noise, or too few samples for the delay search.
  void Validate() const;
};

/// Samples the delay search needs for a window of n intervals: it covers ±n samples.
inline std::size_t ChenStudyMinSamples(int n) { return static_cast<std::size_t>(5 * n + 3); }

/// One order's estimate and what was measured of it.
struct ChenOrderResult {
  int order = 0;                    ///< M
  double predicted_delay_s = 0.0;   ///< Theorem 1 (estimator::Design::DelayS())
  DelayMeasurement measured;        ///< against the truth, searched over ±T
  std::vector<double> estimate;     ///< per sample; NaN until the window is full
};

/// The traces of the study (one entry per sample) and each order's result, in spec order.
struct ChenStudyResult {
  int n = 0;                        ///< window in sampling intervals
  std::vector<double> t_s, x1, truth;
  std::vector<double> measured;     ///< x1 plus the noise (x1 itself without noise)
  std::vector<ChenOrderResult> orders;
  std::size_t samples() const { return t_s.size(); }
};

/// Simulates the oscillator, runs one estimator::StreamingEstimator per order over the
/// (noisy) x1 one sample at a time, and measures each estimate's delay against the true j-th
/// derivative. Deterministic for a given seed. Throws std::invalid_argument for a bad spec
/// (also when duration_s is not a whole number of Ts, from SimulateChen).
ChenStudyResult RunChenStudy(const ChenStudySpec& spec);

/// Writes the CSV (columns t, x1, truth, then y when there is noise, then M<order> per order;
/// empty cells where an estimate is not ready). Throws std::runtime_error when the file
/// cannot be written.
void WriteChenStudyCsv(const std::filesystem::path& csv, const ChenStudySpec& spec,
                       const ChenStudyResult& result);

/// Plots the truth with every estimate, and every estimate's error, with gnuplot (Fig. 1/2).
/// Throws std::runtime_error when gnuplot is missing or fails.
void WriteChenStudyPng(const std::filesystem::path& png, const ChenStudySpec& spec,
                       const ChenStudyResult& result);

}  // namespace derivlab::analysis

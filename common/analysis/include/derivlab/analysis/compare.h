#pragma once
/// @file
/// The causal benchmark of the five differentiator families: test signals with exact
/// derivatives (PyNumDiff's suite plus Chen's oscillator and the pendulum's side-step), noise of
/// a given fraction of each signal's std, every family tuned by the same optimiser with the same
/// budget (tune.h) on seed 0 and scored on seeds 1..K.
///
/// The signals, on t ∈ [−lead, duration), scored from t = 0 (the lead is the warm-up every
/// family gets: max(1 s, 600·Ts), so Levant's start-up rule and the largest tuned window fit):
///  - "sines":    1 + ½ sin(2π·t) + ½ sin(2π·1.7·t) (PyNumDiff's sine), 4 s;
///  - "triangle": the piecewise-linear wave through the extrema of sin(t²) (PyNumDiff's triangle,
///                rising frequency; mirrored for t < 0), 4 s; j = 1 only;
///  - "logistic": K/(1 + (K/x0 − 1)e^(−r t)), K = 2, r = 4, x0 = 0.1 (PyNumDiff's pop_dyn), 4 s;
///  - "lorenz":   x/20 of Lorenz (σ = 10, ρ = 45, β = 8/3) from (5, 1, 3) at t = −6 s
///                (PyNumDiff's lorenz_x; RK4, steps ≤ 0.1 ms), truth σ(y − x)/20, 4 s;
///  - "chen":     x1 of Chen's oscillator (chen.h, the paper's parameters) from its x0 at
///                t = −6 s, analytic derivatives, 4 s;
///  - "pendulum": the pole angle φ* of the designed side-step (trajectory.h, SideStepSpec,
///                hanging rest → rest 0.75 m to the left in 2 s; its φ'*, φ''* from eq. (37) by
///                RK4 on a 1 ms grid, linear between), the step starting at t = 0, 2.5 s.
/// Derivatives j = 1 and 2 (triangle: 1).
///
/// Noise: σ = fraction · std(x over the scored samples). "gaussian": y = x + σ·N(0, 1).
/// "quantised": y = Δ·round((x + o)/Δ) − o with Δ = σ·√12 (so the rounding error's std is σ)
/// and a seeded grid offset o ∈ [0, Δ) per seed (without it every seed would give the same y).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "derivlab/analysis/tune.h"
#include "derivlab/estimator/differentiator.h"

namespace derivlab::analysis {

/// The names of the signals, in their default order.
const std::vector<std::string>& CompareSignalNames();

enum class NoiseKind : std::uint8_t { kGaussian, kQuantised };
/// "gaussian", "quantised".
const char* ToString(NoiseKind k);

/// A clean test signal: samples, exact j-th derivative, first scored sample.
struct CleanSignal {
  std::string name;
  double ts_s = 0.0;
  std::vector<double> t_s, x, truth;
  std::size_t first_scored = 0;
  double scored_std = 0.0;  ///< std of x over the scored samples
};

/// The signal `name` sampled every `ts_s` with its exact `deriv`-th derivative (see the file
/// comment). Throws std::invalid_argument naming the signal for an unknown name, a derivative it
/// does not carry, or a ts_s that is not positive or above 0.05 s.
CleanSignal MakeCleanSignal(const std::string& name, double ts_s, int deriv);

/// `clean` with noise of `fraction`·scored_std of `kind`, drawn from `seed`.
TruthSignal AddNoise(const CleanSignal& clean, double fraction, NoiseKind kind, std::uint64_t seed);

/// The benchmark's grid and effort.
struct CompareSpec {
  std::vector<std::string> signals = CompareSignalNames();
  std::vector<double> ts_s = {0.001, 0.01};
  std::vector<double> noise = {0.001, 0.01, 0.1};  ///< fractions of the signal's std
  std::vector<NoiseKind> kinds = {NoiseKind::kGaussian, NoiseKind::kQuantised};
  std::vector<estimator::Family> families = {
      estimator::Family::kLeastSquares, estimator::Family::kJacobi, estimator::Family::kKalman,
      estimator::Family::kLevant, estimator::Family::kButterworth};
  int seeds = 5;    ///< scored on seeds 1..seeds
  int budget = 60;  ///< differentiator runs per family and grid cell (tuning on seed 0)
  int deriv = 1;
  /// Throws std::invalid_argument naming the field and value: an empty list, an unknown signal,
  /// a ts outside (0, 0.05], a noise fraction ≤ 0 or not finite, seeds < 1, budget < 4, deriv
  /// outside 1..2 or a signal that does not carry it.
  void Validate() const;
};

/// One (signal, ts, noise, kind, family) cell: the tuned parameters and the means over the
/// scored seeds (ns_per_sample: their median).
struct CompareRow {
  std::string signal;
  double ts_s = 0.0;
  double noise = 0.0;
  NoiseKind kind = NoiseKind::kGaussian;
  estimator::Family family = estimator::Family::kLeastSquares;
  std::string params;
  double rmse = 0.0, delay_s = 0.0, r2 = 0.0, tv = 0.0, ns_per_sample = 0.0;
  int evaluations = 0;  ///< the tuner's runs
};

/// Called with one line of progress after every (signal, ts, noise) is done.
using CompareProgress = std::function<void(const std::string& line)>;

/// Runs the grid (spec.Validate() first). Rows in the order signal, ts, noise, kind, family.
std::vector<CompareRow> RunCompare(const CompareSpec& spec, const CompareProgress& progress = {});

/// The header of compare.csv.
inline constexpr const char* kCompareCsvHeader =
    "signal,ts,noise,noise_kind,family,params,rmse,delay_s,r2,tv,ns_per_sample";

/// Writes compare.csv (kCompareCsvHeader, one row per CompareRow, numbers in %.6g). Throws
/// std::runtime_error naming the file when it cannot be written.
void WriteCompareCsv(const std::filesystem::path& csv, const std::vector<CompareRow>& rows);

/// The Markdown table: one line per signal × ts × noise × kind, the RMSE of each family, the
/// smallest in bold.
std::string CompareMarkdown(const std::vector<CompareRow>& rows);

/// The winning family (smallest RMSE) of each (signal, ts, noise, kind) as a coloured map:
/// signals down, ts/kind/noise across. Throws std::runtime_error when gnuplot fails.
void WriteWinnerPng(const std::filesystem::path& png, const std::vector<CompareRow>& rows);

}  // namespace derivlab::analysis

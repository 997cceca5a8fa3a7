#pragma once
/// @file
/// A design's FIR over a whole uniformly sampled signal, by the faster of two kernels: the direct
/// FIR (h·y per window, vectorised across outputs) for short windows, running moments for long
/// ones (O(M) per sample, independent of the window length).

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "derivlab/estimator/design.h"

namespace derivlab::estimator {

/// How UniformFilter computes out[k] = h·y[k−n..k].
enum class FirMethod : std::uint8_t {
  /// Σ_i h_i·y_i in the order of Design::Apply (i = 0..n from 0.0), several outputs at once
  /// in vector registers: Design::Apply's result bit for bit.
  kDirect,
  /// Running moments Σ (y − y_ref)·u^q of blocks of windows about the block's centre, exact
  /// again at the start of every block, projected on the weights' polynomial coefficients:
  /// h·y to rounding (within 1e-10 of Σ|h_i·y_i| in the tests).
  kMoments,
};
/// "direct" or "moments".
const char* ToString(FirMethod m);

/// The method UniformFilter uses for `taps` = n+1 weights of order `order` when none is asked
/// for: kDirect where it is the faster (up to 40 taps for M ≤ 3, 64 above, as measured by
/// derivlab_bench BM_Uniform), kMoments beyond. Either gives the weights' values (see FirMethod).
FirMethod ChooseFirMethod(int taps, int order);

/// FilterUniform's values (out[k] = h·y[k−n..k] for k ≥ n, NaN before) by `method`.
class UniformFilter {
 public:
  /// `method` std::nullopt: ChooseFirMethod(n+1, M) of the design.
  explicit UniformFilter(const Design& design, std::optional<FirMethod> method = std::nullopt);

  FirMethod method() const noexcept { return method_; }
  int taps() const noexcept { return static_cast<int>(weights_.size()); }
  /// Writes out[k] for every k (NaN for k < n). Throws std::invalid_argument when out and y
  /// differ in size. Reads y only; y and out must not overlap.
  void Apply(std::span<const double> y, std::span<double> out) const;
  /// Apply into a new vector.
  std::vector<double> Apply(std::span<const double> y) const;

 private:
  FirMethod method_;
  int deriv_ = 0;
  std::vector<double> weights_;  // oldest first
  // kMoments: blocks of `block_` outputs; powers u^q of the block's samples and the
  // coefficients c_q of each output's window, kLanes doubles per entry (zero-padded).
  int block_ = 0;
  int lanes_ = 0;
  std::vector<double> powers_;  // (n + block_) entries
  std::vector<double> coeffs_;  // block_ entries
};

}  // namespace derivlab::estimator

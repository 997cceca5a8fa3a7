#pragma once
/// @file
/// A digital Butterworth low-pass followed by j backward differences: the plain low-pass-then-
/// difference differentiator.
///
/// The low-pass of order N and cutoff f_c is designed as scipy.signal.butter(N, f_c, fs=1/Ts,
/// output='sos') designs it: the analog prototype's poles p_m = −exp(iπm/(2N)),
/// m = −N+1, −N+3, ..., N−1, scaled to the prewarped cutoff ω_w = 4·tan(π·Wn/2) with
/// Wn = 2·f_c·Ts (the cutoff relative to Nyquist, the sampling rate normalised to 2), mapped by
/// the bilinear transform z = (4 + p)/(4 − p), all N zeros at z = −1; the second-order sections
/// are ordered by the poles' distance to the origin (the farthest from the unit circle first,
/// the real pole of an odd N first), the whole gain is in the first section so that the DC gain
/// is 1, and for an odd N the last section holds the single zero (b = [1, 1, 0]).
/// Each section runs in transposed direct form II with its own two states.
///
/// The estimate: d[0] = f_n, the filtered value at the newest sample, and d[k], k = 1..j, the
/// k-th backward difference of the filtered signal divided by Ts^k, ∇^k f_n / Ts^k. On a
/// non-uniform grid (a spacing more than 1e-6·Ts away from Ts among the newest j+1 samples) the
/// differences are divided differences on the actual times, d[k] = k!·f[t_n, ..., t_{n−k}],
/// which equal ∇^k f_n / Ts^k on the uniform grid; the low-pass itself still treats every
/// sample as one step of Ts. Both estimates refer to the newest sample; the lag the filter
/// introduces is the family's delay (theory.h: the low-pass's DC group delay plus j·Ts/2).
///
/// Start-up: the first sample initialises every section at its steady state for a constant
/// input equal to that sample (scipy's sosfilt_zi scaled by it), so d[0] starts at the first
/// value rather than at zero. The estimate is kNotReady until N + j samples have been accepted
/// since the last Reset(), and kDegraded while a gap (a spacing above 1.5·Ts) lies among the
/// newest N + j samples.

#include <array>
#include <memory>
#include <vector>

#include "derivlab/estimator/differentiator.h"

namespace derivlab::estimator {

/// One second-order section b0 + b1 z⁻¹ + b2 z⁻² over 1 + a1 z⁻¹ + a2 z⁻² (a0 = 1), scipy's row
/// [b0, b1, b2, 1, a1, a2].
struct SecondOrderSection {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;
  /// The section's gain at z = 1.
  double DcGain() const { return (b0 + b1 + b2) / (1.0 + a1 + a2); }
};

/// The sections of the Butterworth low-pass of `order` (1..8) at `cutoff_hz` for sampling time
/// `ts_s`, ⌈order/2⌉ of them, as scipy.signal.butter(order, cutoff_hz, fs=1/ts_s, output='sos').
/// Throws std::invalid_argument (naming the field and value) unless 1 ≤ order ≤ 8, ts_s > 0 and
/// 0 < cutoff_hz < 1/(2·ts_s).
std::vector<SecondOrderSection> ButterworthSections(int order, double cutoff_hz, double ts_s);

/// The Butterworth family (Family::kButterworth); see the file comment.
class ButterworthDifferentiator final : public Differentiator {
 public:
  /// Throws std::invalid_argument for a bad spec or one of another family.
  explicit ButterworthDifferentiator(const DifferentiatorSpec& spec);

  Refusal Push(double t_s, double y) override;
  /// d[0..j] at the newest sample (order = j).
  const Estimate& Current() override;
  /// The new low-pass from the next sample on, its sections started at their steady state for
  /// the newest filtered value; the filtered history and the readiness are kept, so the
  /// differences continue without a gap.
  void Reconfigure(const DifferentiatorSpec& spec) override;
  void Reset() override;
  const DifferentiatorSpec& spec() const noexcept override { return spec_; }
  const StreamCounters& counters() const noexcept override { return counters_; }
  /// The low-pass's impulse response g (from zero state) followed by the differences,
  /// h_k = Σ_m (−1)^m C(j, m) g_{k−m} / Ts^j, newest first; truncated after `max_taps` taps or
  /// once the low-pass's output and states, multiplied by k^{j+1}, have stayed below 1e-12 of
  /// its peak output for j+1 taps (so the tail cut off cannot shift the moments up to order j+1
  /// that theory.h's gain and delay are made of).
  std::optional<std::vector<double>> ImpulseResponse(int max_taps = 100000) const override;

  const std::vector<SecondOrderSection>& sections() const noexcept { return sections_; }

 private:
  struct State {
    double z1 = 0.0, z2 = 0.0;
  };
  double Filter(double x);
  void SteadyState(double x);

  DifferentiatorSpec spec_;
  StreamCounters counters_;
  std::vector<SecondOrderSection> sections_;
  std::vector<State> states_;
  // The newest j+1 filtered values and their times, index 0 newest.
  std::array<double, kMaxOrder + 1> f_{};
  std::array<double, kMaxOrder + 1> t_{};
  std::uint64_t accepted_ = 0;        // since the last Reset()
  std::uint64_t since_gap_ = 0;       // accepted samples since the newest gap (or Reset())
  bool gap_seen_ = false;
  Estimate current_;
  bool current_valid_ = false;
};

/// A Butterworth differentiator for `spec` (throws std::invalid_argument for a bad spec or a
/// spec of another family).
std::unique_ptr<Differentiator> MakeButterworth(const DifferentiatorSpec& spec);

}  // namespace derivlab::estimator

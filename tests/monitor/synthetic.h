#pragma once
// Synthetic plant and estimator for the monitor's unit tests: a smooth multi-tone signal with
// analytic derivatives, white Gaussian sensor noise, and least-squares estimates made here.

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "derivlab/monitor/alignment.h"
#include "derivlab/monitor/monitor.h"

namespace derivlab::monitor::testing {

/// x(t) = Σ a sin(ω t + φ) with its derivatives.
inline double Tone(double t, int deriv) {
  struct C { double a, f, p; };
  static constexpr C kTones[] = {{1.0, 1.3, 0.0}, {0.5, 3.1, 1.0}, {0.2, 0.37, 2.0}};
  double s = 0;
  for (const C& c : kTones) {
    const double w = 2 * std::numbers::pi * c.f;
    s += c.a * std::pow(w, deriv) * std::sin(w * t + c.p + deriv * std::numbers::pi / 2);
  }
  return s;
}

inline TruthSample ToneTruth(std::uint64_t seq, double ts) {
  TruthSample s;
  s.seq = seq;
  s.t_s = seq * ts;
  for (int k = 0; k <= kTruthMaxDeriv; ++k) s.d[k] = k <= 3 ? Tone(s.t_s, k) : NAN;
  return s;
}

/// A causal least-squares estimator over a window of n intervals evaluated at the newest sample,
/// applied to noisy samples; also gives its predicted std σ·‖h‖ and delay (T/2 for M = j).
struct ToneEstimator {
  int deriv, order, n;
  double ts, sigma;
  std::vector<double> h = LsFirWeights(n, ts, order, deriv, n * ts);
  double PredictedStd() const {
    double g = 0;
    for (double w : h) g += w * w;
    return sigma * std::sqrt(g);
  }
  double PredictedDelay() const { return order == deriv ? 0.5 * n * ts : 0.0; }
  /// Estimate for the window ending at `seq` of the noisy samples y (y[k] has seq k).
  EstimateSample At(const std::vector<double>& y, std::uint64_t seq) const {
    EstimateSample e;
    e.source_seq = seq;
    e.sample_time_s = seq * ts;
    e.deriv = deriv;
    e.order = order;
    e.window_s = n * ts;
    e.eval_offset_s = n * ts;
    e.predicted_delay_s = PredictedDelay();
    e.predicted_std = PredictedStd();
    if (seq < static_cast<std::uint64_t>(n)) {
      e.quality = EstimateQuality::kNotReady;
      e.value = NAN;
      return e;
    }
    double v = 0;
    for (int i = 0; i <= n; ++i) v += h[i] * y[seq - n + i];
    e.value = v;
    e.quality = EstimateQuality::kReady;
    e.latency_s = 1e-4;
    return e;
  }
};

/// Noisy samples of the tone for seq 0..count-1.
inline std::vector<double> NoisyTone(std::size_t count, double ts, double sigma, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> y(count);
  for (std::size_t k = 0; k < count; ++k) y[k] = Tone(k * ts, 0) + noise(rng);
  return y;
}

}  // namespace derivlab::monitor::testing

#pragma once
/// @file
/// Algebraic (Jacobi) differentiators as a weighted least-squares fit: Mboup, Join & Fliess,
/// "Numerical differentiation with annihilators in noisy environment", Numerical Algorithms 50
/// (2009) 439-467; Kiltz & Rudolph, "Parametrization of algebraic numerical differentiators to
/// achieve desired filter characteristics", IEEE CDC 2013; the toolbox AlgDiff (Othmane, Kiltz,
/// Rudolph et al.).
///
/// The estimate of x^(k), k = 0..M, is the k-th derivative at the newest sample of the
/// polynomial p of order M that minimises the weighted sum over the window of n+1 samples
///   Σ_i w(τ_i)·(y_i − p(t_i))²,   w(τ) = (1 − τ)^α · τ^β,   α, β > −1,
/// with τ running from 0 at the oldest end of the window to 1 at its newest end. So α shapes
/// the weight at the newest end (α > 0 lowers the newest samples' weight, α < 0 raises it) and β
/// at the oldest end, the orientation of AlgDiff's weight (1 − ϑ)^α(1 + ϑ)^β on ϑ ∈ [−1, 1]
/// with ϑ = 1 at the current time (ϑ = 2τ − 1). α = β = 0 is the paper's least squares
/// (Design) exactly.
///
/// The correspondence with AlgDiff's parameters (continuous time): the j-th derivative of the
/// weighted fit of x with weight (α, β) and order M is the projection of x^(j) onto polynomials
/// of degree M − j with the Jacobi weight (α + j, β + j), which is AlgDiff's differentiator with
/// α_A = α + j, β_A = β + j, N = M − j (its condition α_A, β_A > j − 1 is our α, β > −1). Its
/// delay for M = j is then T·(α + j + 1)/(α + β + 2j + 2) (Kiltz & Rudolph's δ_t), T/2 for
/// α = β; jacobi_test checks this limit on a long window. On the discrete grid theory.h gives
/// the exact delay from the weights.
///
/// Discretisation (a choice, stated here because the literature discretises the continuous
/// kernel instead): sample i of the window (i = 0 oldest, n newest) stands for the i-th of n+1
/// equal cells of [0, 1] and gets the weight at the cell's midpoint, τ_i = (i + ½)/(n+1). Every
/// weight is then finite and positive for α, β > −1 (no sample sits on a singular end), and
/// α = β = 0 gives equal weights. A sample at an arbitrary time t in the window
/// [t_new − T, t_new] gets τ = (t − t_new + T + Ts/2)/(T + Ts), the same rule on the actual times.
///
/// Online: on a uniform grid (spacings within 1e-6·Ts of Ts) the estimate is the FIR of the
/// uniform design over the last n+1 samples (a ring of n+3), O(n·M) per estimate; otherwise it is the
/// exact weighted fit on the actual times of the samples in the window (FitWeights with sample
/// weights), status kDegraded when the window has a gap (a spacing above 1.5·Ts inside it or
/// at its start). kNotReady until the samples cover a full window.

#include <memory>
#include <span>
#include <vector>

#include "derivlab/estimator/differentiator.h"

namespace derivlab::estimator {

/// The weight (1 − τ)^α·τ^β at τ ∈ (0, 1).
double JacobiWeight(double tau, double alpha, double beta);

/// The sample weights of the uniform window of n+1 samples, oldest first:
/// w_i = JacobiWeight((i + ½)/(n+1), α, β). Throws std::invalid_argument for n < 0 or α, β ≤ −1.
std::vector<double> JacobiSampleWeights(int n, double alpha, double beta);

/// The FIR weights of the uniform window for derivatives 0..M at the newest sample, row k for
/// x̂^(k), oldest sample first (n+1 taps): x̂^(k) = Σ_i row_k[i]·y_i. spec.Validate() first.
std::vector<std::vector<double>> JacobiFirWeights(const DifferentiatorSpec& spec);

/// The Jacobi family (Family::kJacobi); see the file comment for the estimate and its status.
class JacobiDifferentiator final : public Differentiator {
 public:
  /// Throws std::invalid_argument for a bad spec or one of another family.
  explicit JacobiDifferentiator(const DifferentiatorSpec& spec);

  Refusal Push(double t_s, double y) override;
  /// d[0..M] at the newest sample.
  const Estimate& Current() override;
  /// New weights from the next estimate on; the samples held are kept (at most the new n+3), so
  /// a window no longer than the old one is ready at once and a longer one is kDegraded until
  /// it has filled.
  void Reconfigure(const DifferentiatorSpec& spec) override;
  void Reset() override;
  const DifferentiatorSpec& spec() const noexcept override { return spec_; }
  const StreamCounters& counters() const noexcept override { return counters_; }
  /// The FIR weights of derivative j, newest sample first (n+1 taps, at most `max_taps`).
  std::optional<std::vector<double>> ImpulseResponse(int max_taps = 100000) const override;

 private:
  struct Sample {
    double t;
    double y;
  };
  const Sample& FromNewest(std::size_t k) const;
  void Resize(std::size_t capacity);
  void ComputeUniform();
  void ComputeNonUniform();

  DifferentiatorSpec spec_;
  StreamCounters counters_;
  std::vector<std::vector<double>> fir_;  // rows 0..M, oldest first
  std::vector<Sample> ring_;              // the newest n+3 samples
  std::size_t head_ = 0;                  // next write
  std::size_t size_ = 0;
  double last_t_ = 0.0;
  std::size_t uniform_run_ = 0;  // consecutive samples ending at the newest, spaced by Ts
  bool warm_ = false;            // has been ready since the last Reset()
  Estimate current_;
  bool current_valid_ = false;
};

/// A Jacobi differentiator for `spec` (throws std::invalid_argument for a bad spec or a spec
/// of another family).
std::unique_ptr<Differentiator> MakeJacobi(const DifferentiatorSpec& spec);

}  // namespace derivlab::estimator

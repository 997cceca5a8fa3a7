#pragma once
/// @file
/// Levant's arbitrary-order robust exact differentiator (Family::kLevant), discretised.
///
/// Continuous form: the RECURSIVE form of A. Levant, "Higher-order sliding modes,
/// differentiation and output-feedback control", Int. J. Control 76(9-10):924–941, 2003.
/// For order n = spec.levant_order, input f = y and L = spec.lipschitz (|f^(n+1)| ≤ L):
///   ż_0 = v_0,  v_0 = −λ_n L^(1/(n+1)) |z_0 − f|^(n/(n+1)) sign(z_0 − f) + z_1
///   ż_i = v_i,  v_i = −λ_(n−i) L^(1/(n+1−i)) |z_i − v_(i−1)|^((n−i)/(n+1−i)) sign(z_i − v_(i−1))
///                     + z_(i+1)                                                (1 ≤ i < n)
///   ż_n = v_n,  v_n = −λ_0 L sign(z_n − v_(n−1))
/// z_i estimates f^(i). The gains (spec.lambdas[i] = λ_i, empty: these) are the values Levant
/// (2003) gives for the recursive form, valid for n ≤ 5: λ_0 = 1.1, λ_1 = 1.5, λ_2 = 2,
/// λ_3 = 3, λ_4 = 5, λ_5 = 8 (for order n the first n+1 are used). They are NOT the gains of the
/// non-recursive form (Levant 2005; Cruz-Zavala & Moreno), which this class does not implement.
///
/// Discretisation: the homogeneous discrete differentiator of J. Livne, A. Levant, "Proper
/// discretization of homogeneous differentiators", Automatica 50(8):2007–2014, 2014: explicit
/// Euler of the recursive form plus the Taylor terms of the chain, for the actual step τ = t_k −
/// t_(k−1) of every sample,
///   z_i(t_k) = z_i(t_(k−1)) + τ·v_i(t_(k−1)) + Σ_(l=2)^(n−i) τ^l / l! · z_(i+l)(t_(k−1)),
/// with v_i evaluated on z(t_(k−1)) and f(t_(k−1)). It keeps the continuous differentiator's
/// homogeneity, so on noiseless input its asymptotic accuracy is |z_i − f^(i)| ≤ μ_i L τ^(n+1−i),
/// and with noise of amplitude ε it is μ_i L ρ^(n+1−i), ρ = max(τ, (ε/L)^(1/(n+1))).
/// The estimate after the sample at t_k is z(t_k): it uses the samples up to t_(k−1) (the new
/// sample enters the next step). A gap (dt > 1.5·Ts) is one longer step, counted in gaps.
///
/// Initialisation: z_0 = the first sample, z_1..z_n = 0. Status: the convergence time depends on
/// the unknown initial derivatives (it grows as (|f^(i)(t_0)|/L)^(1/(n+1−i))), so readiness is a
/// stated start-up rule, not a proof of convergence: kNotReady (NaN) until
/// LevantWarmupSamples(spec) = 100·(n+1) samples have been accepted since the start (or since a
/// change of order), then kReady. The family is nonlinear: ImpulseResponse() is std::nullopt.

#include <memory>
#include <optional>
#include <vector>

#include "derivlab/estimator/differentiator.h"

namespace derivlab::estimator {

/// λ_0..λ_5 for the recursive form (Levant 2003).
inline constexpr double kLevantLambdas[6] = {1.1, 1.5, 2.0, 3.0, 5.0, 8.0};

/// The samples after which a Levant differentiator reports kReady: 100·(levant_order + 1).
int LevantWarmupSamples(const DifferentiatorSpec& spec);

/// Levant's differentiator for `spec` (family kLevant, 0 ≤ deriv ≤ levant_order ≤ 5, lipschitz
/// > 0, ts_s > 0, lambdas empty or levant_order+1 positive values). Throws std::invalid_argument
/// naming the field and value otherwise.
std::unique_ptr<Differentiator> MakeLevant(const DifferentiatorSpec& spec);

/// The concrete class.
class LevantDifferentiator final : public Differentiator {
 public:
  /// Throws std::invalid_argument as MakeLevant.
  explicit LevantDifferentiator(const DifferentiatorSpec& spec);

  Refusal Push(double t_s, double y) override;
  const Estimate& Current() override;
  /// Keeps z (no jump): a new L or λ's apply from the next step. A new order keeps z_0..z_min
  /// (new entries 0) and starts the warm-up again. Counted in reconfigurations.
  void Reconfigure(const DifferentiatorSpec& spec) override;
  void Reset() override;
  const DifferentiatorSpec& spec() const noexcept override { return spec_; }
  const StreamCounters& counters() const noexcept override { return counters_; }
  /// std::nullopt: the differentiator is nonlinear.
  std::optional<std::vector<double>> ImpulseResponse(int max_taps = 100000) const override;

 private:
  void Step(double tau_s);

  DifferentiatorSpec spec_;
  StreamCounters counters_;
  std::vector<double> lambdas_;  // λ_0..λ_n in force
  std::vector<double> z_;        // z_0..z_n
  std::optional<double> last_t_;
  double last_y_ = 0.0;
  long long warm_ = 0;  // accepted samples since the start or a change of order
  long long samples_ = 0;
  Estimate current_;
  bool current_valid_ = false;
};

}  // namespace derivlab::estimator

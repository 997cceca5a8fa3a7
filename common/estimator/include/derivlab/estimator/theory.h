#pragma once
/// @file
/// The theory of a linear time-invariant differentiator from its impulse response h on the
/// uniform grid Ts (Differentiator::ImpulseResponse: h[0] weights the newest sample, h[k] the
/// sample k·Ts older), so that the estimate of x^(j) at the newest sample t is
///   x̂^(j)(t) = Σ_k h_k · y(t − k·Ts).
/// Every figure refers to the newest sample (an LS design evaluated elsewhere in its window
/// adds its evaluation offset to the delay).
///
/// The moments μ_m = Σ_k h_k (−k·Ts)^m / m! carry the whole polynomial behaviour: for
/// x(t − s) = Σ_m x^(m)(t) (−s)^m/m!, the estimate is Σ_m μ_m x^(m)(t). A differentiator that
/// is exact on polynomials of degree ≤ j has μ_m = 0 for m < j and μ_j = 1 (all of derivlab's
/// linear families are), and on a polynomial of degree j+1 its estimate is
///   x^(j)(t) + μ_{j+1} x^(j+1)(t) = x^(j)(t − τ),   τ = −μ_{j+1},
/// the paper's delay (Section III): T/2 for least squares with M = j, 0 for M ≥ j+1.
/// Equivalently H(e^{iωTs}) = Σ_m μ_m (iω)^m, so H/(iω)^j = μ_j + μ_{j+1}·iω + ... ≈ e^{−iωτ}:
/// τ is also the low-frequency phase delay against the ideal differentiator.

#include <complex>
#include <span>

namespace derivlab::estimator::theory {

/// Var(x̂)/σ² = Σ h_k² for white measurement noise of variance σ² (eq. (7) for least squares).
/// Throws std::invalid_argument for an empty h.
double NoiseGain(std::span<const double> h);

/// μ_m = Σ_k h_k (−k·Ts)^m / m! (units of h times s^m), accumulated in long double.
/// Throws std::invalid_argument for an empty h, ts_s ≤ 0 or m < 0.
double Moment(std::span<const double> h, double ts_s, int m);

/// The delay τ (s) of the j-th derivative estimate on a polynomial of degree j+1:
/// τ = −μ_{j+1}/μ_j, which is the paper's −μ_{j+1} for a differentiator with μ_j = 1; the
/// division keeps the figure meaningful for an h whose gain is off by a truncation (an IIR
/// response cut at 1e-12). Precondition: μ_m = 0 for m < j (not checked; Moment tells).
/// Throws std::invalid_argument for an empty h, ts_s ≤ 0, deriv < 0 or μ_j = 0.
double Delay(std::span<const double> h, double ts_s, int deriv);

/// H(e^{iωTs}) = Σ_k h_k e^{−iω k Ts} at angular frequency `omega_rad_s` (rad/s, finite).
std::complex<double> FrequencyResponse(std::span<const double> h, double ts_s, double omega_rad_s);

/// H(e^{iωTs}) / (iω)^j, the response against the ideal differentiator: 1 for a perfect one,
/// ≈ e^{−iωτ} at low frequency. At ω = 0 it is the limit μ_j (for μ_m = 0, m < j).
std::complex<double> ResponseVsIdeal(std::span<const double> h, double ts_s, double omega_rad_s,
                                     int deriv);

}  // namespace derivlab::estimator::theory

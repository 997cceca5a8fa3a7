#pragma once
/// @file
/// One online differentiator interface for every family derivlab compares: push a timestamped
/// sample, read the estimates of derivatives 0..j with a status, reconfigure between samples.
/// Every family refuses NaN, duplicate and out-of-order samples exactly as the least-squares
/// path does (CheckSample in refusal.h), counts them in StreamCounters, and leaves its state
/// unchanged by a refused sample.
///
/// The families:
///  - kLeastSquares: the paper's estimator (StreamingEstimator), parameters order M, window n·Ts
///    and evaluation point;
///  - kJacobi: the algebraic (Jacobi-weighted least-squares) differentiators, parameters α, β
///    and the window; α = β = 0 is least squares;
///  - kKalman: a Kalman filter on an integrator chain of order r driven by white noise of
///    intensity q, measured with variance r_var; exact discretisation for any dt;
///  - kLevant: Levant's arbitrary-order robust exact differentiator (nonlinear), discretised;
///    parameters L (a bound of |x^(order+1)|) and the λ's;
///  - kButterworth: a Butterworth low-pass (filter_order, cutoff_hz) followed by j backward
///    differences.
/// The linear ones have an impulse response on the uniform grid (ImpulseResponse), from which
/// theory.h derives their noise gain, delay and frequency response.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/refusal.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::estimator {

/// The differentiator families.
enum class Family : std::uint8_t { kLeastSquares, kJacobi, kKalman, kLevant, kButterworth };

/// "ls", "jacobi", "kalman", "levant", "butterworth".
const char* ToString(Family f);
/// The inverse of ToString; std::nullopt for any other text.
std::optional<Family> ParseFamily(std::string_view text);

/// The parameters of one differentiator: the common ones, then each family's own (only the
/// members of `family` are read; the others keep their defaults).
struct DifferentiatorSpec {
  Family family = Family::kLeastSquares;
  int deriv = 1;       ///< j, the highest derivative asked for; estimates hold 0..max(j, order)
  double ts_s = 1e-3;  ///< nominal sampling time Ts (s)

  // kLeastSquares and kJacobi: the window of n+1 samples (T = n·Ts) and the polynomial order.
  int order = 1;                   ///< M, j ≤ M ≤ kMaxOrder
  int n = 50;                      ///< window length in sampling intervals
  EvalPoint at = EvalPoint::End();  ///< evaluation point (kLeastSquares only; kJacobi: the end)
  // kJacobi: the weight (1−τ)^α·τ^β on the window, τ ∈ [0, 1] from the oldest to the newest.
  double alpha = 0.0;  ///< α > −1
  double beta = 0.0;   ///< β > −1

  // kKalman: state (x, ẋ, ..., x^(r−1)), x^(r) = w white with intensity q.
  int chain_order = 2;   ///< r, j+1 ≤ r ≤ kMaxOrder+1 (r = 2: a constant-velocity model for j = 1)
  double q = 1e4;        ///< process noise intensity of x^(r) (units of x² / s^(2r−1)), > 0
  double r_var = 1e-4;   ///< measurement noise variance σ² (units of x²), > 0

  // kLevant: the differentiator of order `levant_order` ≥ j for |x^(levant_order+1)| ≤ L.
  int levant_order = 2;  ///< n_L, j ≤ n_L ≤ 5
  double lipschitz = 1.0;  ///< L > 0 (units of x / s^(n_L+1))
  /// λ_0..λ_nL; empty: the literature's values for n_L (cited in levant.h).
  std::vector<double> lambdas;

  // kButterworth: a low-pass of `filter_order` at `cutoff_hz`, then j backward differences.
  int filter_order = 2;    ///< 1 ≤ order ≤ 8
  double cutoff_hz = 20.0;  ///< 0 < cutoff < Nyquist (1 / (2 Ts))

  /// Throws std::invalid_argument naming the family, the field and the value for a bad common
  /// parameter or a bad parameter of `family` ("kalman: q -1 is not positive"). Checked in this
  /// order: deriv (0..kMaxOrder), ts_s (> 0, finite), then the family's own: kLeastSquares as
  /// DesignSpec::Validate; kJacobi the same with at = end, α, β > −1; kKalman
  /// j+1 ≤ chain_order ≤ kMaxOrder+1, q, r_var > 0; kLevant j ≤ levant_order ≤ 5,
  /// lipschitz > 0, lambdas empty or levant_order+1 positive values; kButterworth
  /// 1 ≤ filter_order ≤ 8, 0 < cutoff_hz < 1/(2·ts_s). Every real number must be finite.
  void Validate() const;
  /// The family's parameters as text, for reports: "M=1 T=0.05s at=end",
  /// "M=1 alpha=1 beta=0 T=0.05s", "r=2 q=10000 r_var=0.0001", "order=2 L=1" (with
  /// " lambdas=a,b,c" when given), "order=2 fc=20Hz".
  std::string ParamsText() const;
};

/// An online differentiator of one family.
class Differentiator {
 public:
  virtual ~Differentiator() = default;

  /// Pushes one sample: Refusal::kNone when accepted; a refused sample (CheckSample against the
  /// newest accepted time) is counted and leaves the state unchanged.
  virtual Refusal Push(double t_s, double y) = 0;
  /// The estimate after the newest accepted sample: d[0..order] with order ≥ spec().deriv.
  /// Status kNotReady until the family has what it needs (a full window; a converged filter
  /// state is the family's own rule, stated in its header).
  virtual const Estimate& Current() = 0;
  /// Changes the parameters between two samples (same family; a change of family is a new
  /// object). Throws std::invalid_argument for a bad spec or another family, leaving the old one
  /// in force.
  virtual void Reconfigure(const DifferentiatorSpec& spec) = 0;
  /// Forgets the state (counters are kept).
  virtual void Reset() = 0;

  virtual const DifferentiatorSpec& spec() const noexcept = 0;
  virtual const StreamCounters& counters() const noexcept = 0;

  /// A linear time-invariant family's impulse response from the measurement to the j-th
  /// derivative estimate on the uniform grid Ts, h[0] for the newest sample, truncated after
  /// `max_taps` taps or where it has decayed below 1e-12 of its peak (recursive families; the
  /// family's header states its exact rule);
  /// std::nullopt for a nonlinear family (kLevant).
  virtual std::optional<std::vector<double>> ImpulseResponse(int max_taps = 100000) const = 0;
};

/// `spec` when it is of family `f` and valid (DifferentiatorSpec::Validate): what each family
/// checks before it takes a spec. Throws std::invalid_argument "<f>: family <g> is not <f>" or
/// Validate's message.
const DifferentiatorSpec& CheckedFor(Family f, const DifferentiatorSpec& spec);

/// Counts `r` in `counters` by its reason (kNonFinite, kDuplicate, kOutOfOrder); true when `r`
/// refuses the sample (anything but kNone), so that Push returns at once.
bool CountRefusal(Refusal r, StreamCounters& counters);

/// A differentiator for `spec` (spec.Validate() first: throws std::invalid_argument).
std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorSpec& spec);

}  // namespace derivlab::estimator

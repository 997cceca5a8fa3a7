#pragma once
/// @file
/// Chen's chaotic oscillator, the paper's demonstration signal (Section V-A, eq. (35)-(36)):
///
///     ẋ1 = a(x2 − x1),  ẋ2 = (c − a)x1 + c·x2 − x1·x3,  ẋ3 = x1·x2 − b·x3.
///
/// The state is integrated with an adaptive Dormand-Prince 5(4) stepper (Boost.Odeint) at tight
/// tolerances, and each sample carries the analytic derivatives of x1 (eq. (35), (36) and the
/// next one), so an estimator can be compared against a trustworthy truth.

#include <array>
#include <vector>

namespace derivlab {

/// The oscillator's parameters, initial state and integration accuracy.
struct ChenParams {
  double a = 35.0;
  double b = 3.0;
  double c = 28.0;
  std::array<double, 3> x0{-10.0, 0.0, 20.0};  ///< x(0), the paper's initial state
  double abs_tol = 1e-12;  ///< absolute error tolerance of each integration step
  double rel_tol = 1e-12;  ///< relative error tolerance of each integration step

  /// Throws std::invalid_argument naming the field and value when a value is not finite or a
  /// tolerance is not positive.
  void Validate() const;
};

/// x = (x1, x2, x3).
using ChenState = std::array<double, 3>;

/// The right-hand side of eq. (35): ẋ for state `x`.
ChenState ChenRhs(const ChenParams& p, const ChenState& x);

/// Highest derivative of x1 that samples carry analytically.
inline constexpr int kChenMaxDeriv = 3;

/// One sample of the oscillator with the true derivatives of x1 at that instant.
struct ChenSample {
  double t_s = 0.0;
  double x1 = 0.0, x2 = 0.0, x3 = 0.0;
  double dx1 = 0.0;    ///< ẋ1, eq. (35)
  double ddx1 = 0.0;   ///< ẍ1, eq. (36)
  double dddx1 = 0.0;  ///< x1''' = a(ẍ2 − ẍ1), by differentiating eq. (36)
  /// The j-th derivative of x1 (j = 0 is x1 itself); throws std::out_of_range for j outside
  /// 0..kChenMaxDeriv.
  double Derivative(int j) const;
};

/// The sample (state and analytic derivatives) for state `x` at time `t_s`.
ChenSample MakeChenSample(const ChenParams& p, double t_s, const ChenState& x);

/// Integrates the oscillator forward, one sample at a time. Each call integrates from the
/// current time to the requested time with an adaptive step that ends exactly there, so
/// sampling does not change the trajectory beyond the tolerances.
class ChenStepper {
 public:
  /// Starts at t = 0 in `params.x0`; throws std::invalid_argument for bad params.
  explicit ChenStepper(const ChenParams& params);

  /// Integrates to `t_s` (≥ the current time; throws std::invalid_argument otherwise) and
  /// returns the sample there.
  ChenSample AdvanceTo(double t_s);
  /// Integrates `dt_s` ≥ 0 seconds forward and returns the sample there.
  ChenSample Advance(double dt_s) { return AdvanceTo(t_s_ + dt_s); }
  /// The sample at the current time.
  ChenSample Current() const { return MakeChenSample(params_, t_s_, x_); }

  double t_s() const noexcept { return t_s_; }
  const ChenState& state() const noexcept { return x_; }
  const ChenParams& params() const noexcept { return params_; }

 private:
  ChenParams params_;
  ChenState x_;
  double t_s_ = 0.0;
};

/// Samples the oscillator at t = k·ts_s for k = 0..round(duration_s/ts_s) (the first sample is
/// x0 at t = 0). Throws std::invalid_argument when ts_s or duration_s is not positive and finite,
/// or when duration_s is not a whole number of samples (to 1e-9 relative).
std::vector<ChenSample> SimulateChen(const ChenParams& params, double ts_s, double duration_s);

}  // namespace derivlab

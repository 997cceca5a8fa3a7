#include "derivlab/chen/chen.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <boost/numeric/odeint.hpp>

namespace derivlab {
namespace {

void RequireFinite(const char* field, double v) {
  if (!std::isfinite(v)) {
    throw std::invalid_argument(std::string("ChenParams: ") + field + " " + std::to_string(v) +
                                " is not finite");
  }
}

}  // namespace

void ChenParams::Validate() const {
  RequireFinite("a", a);
  RequireFinite("b", b);
  RequireFinite("c", c);
  RequireFinite("x0[0]", x0[0]);
  RequireFinite("x0[1]", x0[1]);
  RequireFinite("x0[2]", x0[2]);
  if (!(abs_tol > 0.0) || !std::isfinite(abs_tol)) {
    throw std::invalid_argument("ChenParams: abs_tol " + std::to_string(abs_tol) +
                                " must be positive");
  }
  if (!(rel_tol > 0.0) || !std::isfinite(rel_tol)) {
    throw std::invalid_argument("ChenParams: rel_tol " + std::to_string(rel_tol) +
                                " must be positive");
  }
}

ChenState ChenRhs(const ChenParams& p, const ChenState& x) {
  // eq. (35)
  return {p.a * (x[1] - x[0]), (p.c - p.a) * x[0] + p.c * x[1] - x[0] * x[2],
          x[0] * x[1] - p.b * x[2]};
}

double ChenSample::Derivative(int j) const {
  switch (j) {
    case 0: return x1;
    case 1: return dx1;
    case 2: return ddx1;
    case 3: return dddx1;
    default:
      throw std::out_of_range("Chen oscillator: derivative " + std::to_string(j) +
                              " of x1 is not available (0.." + std::to_string(kChenMaxDeriv) +
                              ")");
  }
}

ChenSample MakeChenSample(const ChenParams& p, double t_s, const ChenState& x) {
  const ChenState dx = ChenRhs(p, x);
  ChenSample s;
  s.t_s = t_s;
  s.x1 = x[0];
  s.x2 = x[1];
  s.x3 = x[2];
  s.dx1 = dx[0];
  // eq. (36): ẍ1 = a(ẋ2 − ẋ1) = a(c(x1 + x2) − a·x2 − x1·x3)
  s.ddx1 = p.a * (p.c * (x[0] + x[1]) - p.a * x[1] - x[0] * x[2]);
  // x1''' = a(ẍ2 − ẍ1) with ẍ2 = (c − a)ẋ1 + c·ẋ2 − ẋ1·x3 − x1·ẋ3
  const double ddx2 = (p.c - p.a) * dx[0] + p.c * dx[1] - dx[0] * x[2] - x[0] * dx[2];
  s.dddx1 = p.a * (ddx2 - s.ddx1);
  return s;
}

ChenStepper::ChenStepper(const ChenParams& params) : params_(params), x_(params.x0) {
  params_.Validate();
}

ChenSample ChenStepper::AdvanceTo(double t_s) {
  if (!std::isfinite(t_s) || t_s < t_s_) {
    throw std::invalid_argument("ChenStepper: cannot integrate back from t = " +
                                std::to_string(t_s_) + " s to " + std::to_string(t_s) + " s");
  }
  if (t_s > t_s_) {
    namespace odeint = boost::numeric::odeint;
    const ChenParams& p = params_;
    auto rhs = [&p](const ChenState& x, ChenState& dxdt, double /*t*/) { dxdt = ChenRhs(p, x); };
    auto stepper = odeint::make_controlled(params_.abs_tol, params_.rel_tol,
                                           odeint::runge_kutta_dopri5<ChenState>());
    // The first trial step: a fraction of the interval; the controller adapts it and the last
    // step is shortened to end exactly at t_s.
    const double dt0 = std::min(t_s - t_s_, 1e-4);
    odeint::integrate_adaptive(stepper, rhs, x_, t_s_, t_s, dt0);
    t_s_ = t_s;
  }
  return Current();
}

std::vector<ChenSample> SimulateChen(const ChenParams& params, double ts_s, double duration_s) {
  if (!(ts_s > 0.0) || !std::isfinite(ts_s)) {
    throw std::invalid_argument("SimulateChen: ts_s " + std::to_string(ts_s) +
                                " must be positive and finite");
  }
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("SimulateChen: duration_s " + std::to_string(duration_s) +
                                " must be positive and finite");
  }
  const double steps = duration_s / ts_s;
  const double rounded = std::round(steps);
  if (std::abs(steps - rounded) > 1e-9 * std::max(1.0, steps) || rounded > 1e9) {
    throw std::invalid_argument("SimulateChen: duration_s " + std::to_string(duration_s) +
                                " is not a whole number of samples of ts_s " +
                                std::to_string(ts_s));
  }
  const auto count = static_cast<std::size_t>(rounded);
  ChenStepper stepper(params);
  std::vector<ChenSample> out;
  out.reserve(count + 1);
  out.push_back(stepper.Current());
  for (std::size_t k = 1; k <= count; ++k) {
    // t = k·Ts exactly (no accumulated rounding of the sampling grid).
    out.push_back(stepper.AdvanceTo(static_cast<double>(k) * ts_s));
  }
  return out;
}

}  // namespace derivlab

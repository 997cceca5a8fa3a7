#include "derivlab/pendulum/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include <boost/numeric/odeint.hpp>

namespace derivlab::pendulum {
namespace {

using Poly = std::vector<double>;  // coefficients, lowest power first

Poly Mul(const Poly& a, const Poly& b) {
  Poly c(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  return c;
}
Poly Deriv(const Poly& a) {
  if (a.size() <= 1) return Poly{0.0};
  Poly d(a.size() - 1);
  for (std::size_t i = 1; i < a.size(); ++i) d[i - 1] = a[i] * static_cast<double>(i);
  return d;
}
double Eval(const Poly& a, double x) {
  double r = 0.0;
  for (std::size_t i = a.size(); i-- > 0;) r = r * x + a[i];
  return r;
}

/// A function of t given as a polynomial in τ ∈ [0,1] (in_tau) or s = 2τ−1, with its first three
/// derivatives precomputed.
struct Basis {
  std::array<Poly, 4> d;  // d[k] = k-th derivative wrt the polynomial's own variable
  bool in_tau = false;
  double Value(double tau, int deriv, double duration_s) const {
    if (tau <= 0.0 || tau >= 1.0) {
      if (deriv > 0) return 0.0;
      tau = std::clamp(tau, 0.0, 1.0);
    }
    const double var = in_tau ? tau : 2.0 * tau - 1.0;
    const double scale = (in_tau ? 1.0 : 2.0) / duration_s;
    return Eval(d[deriv], var) * std::pow(scale, deriv);
  }
};

Basis MakeBasis(const Poly& p, bool in_tau) {
  Basis b;
  b.in_tau = in_tau;
  b.d[0] = p;
  for (int k = 1; k < 4; ++k) b.d[k] = Deriv(b.d[k - 1]);
  return b;
}

Basis SetPoint() { return MakeBasis({0, 0, 0, 0, 35, -84, 70, -20}, true); }

std::vector<Basis> Shapes(int count) {
  // ψ_k(s) = (1 − s²)⁴·P_k(s).
  const Poly w = Mul(Mul(Poly{1, 0, -1}, Poly{1, 0, -1}), Mul(Poly{1, 0, -1}, Poly{1, 0, -1}));
  std::vector<Poly> legendre{Poly{1.0}, Poly{0.0, 1.0}};
  while (static_cast<int>(legendre.size()) < count) {
    const int n = static_cast<int>(legendre.size()) - 1;
    Poly next = Mul(Poly{0.0, (2.0 * n + 1.0) / (n + 1.0)}, legendre[n]);
    const Poly& prev = legendre[n - 1];
    for (std::size_t i = 0; i < prev.size(); ++i) next[i] -= n / (n + 1.0) * prev[i];
    legendre.push_back(next);
  }
  std::vector<Basis> out;
  for (int k = 0; k < count; ++k) out.push_back(MakeBasis(Mul(w, legendre[k]), false));
  return out;
}

struct Problem {
  PendulumParams pp;
  TrajectorySpec spec;
  Basis set_point = SetPoint();
  std::vector<Basis> free;  // ψ_k, then S if the end is free
  double Tau(double t) const { return (t - spec.t0_s) / spec.duration_s; }
  double BaseX(double t, int deriv) const {
    const double v = (spec.x_end_m - spec.x_start_m) * set_point.Value(Tau(t), deriv, spec.duration_s);
    return deriv == 0 ? spec.x_start_m + v : v;
  }
  double Free(std::size_t k, double t, int deriv) const {
    return free[k].Value(Tau(t), deriv, spec.duration_s);
  }
  double Accel(const Eigen::VectorXd& p, double t) const {
    double a = BaseX(t, 2);
    for (std::size_t k = 0; k < free.size(); ++k) a += p[k] * Free(k, t, 2);
    return a;
  }
};

struct ShotResult {
  double phi_end = 0.0;
  double omega_end = 0.0;
  Eigen::MatrixXd jac;  // 2 × P
};

ShotResult Shoot(const Problem& pr, const Eigen::VectorXd& p) {
  const std::size_t np = pr.free.size();
  using State = std::vector<double>;
  State y(2 + 2 * np, 0.0);
  y[0] = pr.spec.phi_start_rad;
  y[1] = pr.spec.omega_start_rad_s;
  const PendulumParams& q = pr.pp;
  std::vector<double> ak(np);
  auto rhs = [&](const State& s, State& ds, double t) {
    const double phi = s[0], om = s[1];
    double a = pr.BaseX(t, 2);
    for (std::size_t k = 0; k < np; ++k) {
      ak[k] = pr.Free(k, t, 2);
      a += p[k] * ak[k];
    }
    const double c = std::cos(phi), sn = std::sin(phi);
    ds[0] = om;
    ds[1] = (q.g_m_s2 * q.l_m * sn - q.l_m * a * c) / q.j_over_m_m2 - q.d_per_s * om;
    // Variational equations: ∂/∂p_k of eq. (37).
    for (std::size_t k = 0; k < np; ++k) {
      const double sk = s[2 + k], wk = s[2 + np + k];
      ds[2 + k] = wk;
      ds[2 + np + k] =
          ((q.g_m_s2 * q.l_m * c + q.l_m * a * sn) * sk - q.l_m * ak[k] * c) / q.j_over_m_m2 -
          q.d_per_s * wk;
    }
  };
  boost::numeric::odeint::runge_kutta4<State> stepper;
  const int steps = static_cast<int>(std::lround(pr.spec.duration_s / pr.spec.ts_s));
  const double h = pr.spec.duration_s / steps;
  for (int i = 0; i < steps; ++i) stepper.do_step(rhs, y, pr.spec.t0_s + i * h, h);
  ShotResult r;
  r.phi_end = y[0];
  r.omega_end = y[1];
  r.jac.resize(2, static_cast<Eigen::Index>(np));
  for (std::size_t k = 0; k < np; ++k) {
    r.jac(0, static_cast<Eigen::Index>(k)) = y[2 + k];
    r.jac(1, static_cast<Eigen::Index>(k)) = y[2 + np + k];
  }
  return r;
}

void CheckFinite(const char* field, double v) {
  if (!std::isfinite(v)) {
    std::ostringstream s;
    s << field << " " << v << " must be finite";
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

void TrajectorySpec::Validate() const {
  auto bad = [&](const char* field, double v, const char* why) {
    std::ostringstream s;
    s << name << ": " << field << " " << v << " " << why;
    throw std::invalid_argument(s.str());
  };
  for (auto [f, v] : {std::pair{"t0_s", t0_s}, {"x_start_m", x_start_m}, {"x_end_m", x_end_m},
                      {"phi_start_rad", phi_start_rad}, {"omega_start_rad_s", omega_start_rad_s},
                      {"phi_end_rad", phi_end_rad}, {"omega_end_rad_s", omega_end_rad_s},
                      {"x_centre_m", x_centre_m}}) {
    CheckFinite(f, v);
  }
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) bad("duration_s", duration_s, "must be > 0");
  if (!(ts_s > 0.0) || ts_s > duration_s / 10) bad("ts_s", ts_s, "must be in (0, duration/10]");
  if (shape_functions < 0 || shape_functions > 16) {
    bad("shape_functions", shape_functions, "must be in [0, 16]");
  }
  if (shape_functions + (free_end_position ? 1 : 0) < 2) {
    bad("shape_functions", shape_functions, "gives fewer than 2 free parameters for 2 conditions");
  }
  if (!(rail_half_length_m > 0.0)) bad("rail_half_length_m", rail_half_length_m, "must be > 0");
  if (!(margin_m >= 0.0) || margin_m >= rail_half_length_m) bad("margin_m", margin_m, "must be in [0, rail)");
  if (!(range_weight >= 0.0)) bad("range_weight", range_weight, "must be >= 0");
  if (!(accel_weight >= 0.0)) bad("accel_weight", accel_weight, "must be >= 0");
  if (!(param_weight > 0.0)) bad("param_weight", param_weight, "must be > 0");
  if (continuation_steps < 1) bad("continuation_steps", continuation_steps, "must be >= 1");
  if (max_iterations < 1) bad("max_iterations", max_iterations, "must be >= 1");
  if (!(tolerance > 0.0)) bad("tolerance", tolerance, "must be > 0");
  const double limit = rail_half_length_m - margin_m;
  if (std::abs(x_start_m) > limit) bad("x_start_m", x_start_m, "is outside the rail's margin");
  if (std::abs(x_end_m) > limit) bad("x_end_m", x_end_m, "is outside the rail's margin");
}

std::string DesignReport::Summary(const std::string& name) const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s: %s in %d iterations, boundary error %.2e, cart range [%.3f, %.3f] m, "
                "peak |u*| %.3f m/s, peak |u̇*| %.3f m/s², peak |φ'*| %.2f rad/s",
                name.c_str(), converged ? "converged" : "NOT converged", iterations,
                boundary_error, x_min_m, x_max_m, peak_velocity_m_s, peak_accel_m_s2,
                peak_omega_rad_s);
  return buf;
}

TrajectorySpec SideStepSpec() {
  TrajectorySpec s;
  s.name = "side-step";
  s.t0_s = -2.0;
  s.duration_s = 2.0;
  s.x_start_m = 0.6;
  s.x_end_m = -0.15;
  s.phi_start_rad = s.phi_end_rad = std::numbers::pi;
  s.shape_functions = 4;
  s.x_centre_m = 0.225;
  s.range_weight = 0.0;   // the set-point transition fixes the range; keep the pole quiet
  s.accel_weight = 1.0;
  return s;
}

TrajectorySpec SwingUpSpec() {
  TrajectorySpec s;
  s.name = "swing-up";
  s.t0_s = 0.0;
  s.duration_s = 2.1;
  s.x_start_m = -0.15;
  s.x_end_m = -0.15;
  s.free_end_position = true;
  s.phi_start_rad = std::numbers::pi;
  s.phi_end_rad = 2.0 * std::numbers::pi;  // swinging through φ = 3π/2 (cart range fits better)
  s.shape_functions = 8;
  s.x_centre_m = 0.0;
  s.range_weight = 1.0;
  s.accel_weight = 1e-3;
  s.continuation_steps = 24;
  return s;
}

double Trajectory::Cart(double t_s, int deriv) const {
  static const Basis set_point = SetPoint();
  const double tau = (t_s - t0_s_) / duration_s_;
  double v = x_step_m_ * set_point.Value(tau, deriv, duration_s_);
  if (deriv == 0) v += x_start_m_;
  thread_local std::vector<Basis> cache;
  if (static_cast<Eigen::Index>(cache.size()) < params_.size()) cache = Shapes(static_cast<int>(params_.size()));
  for (Eigen::Index k = 0; k < params_.size(); ++k) {
    v += params_[k] * cache[static_cast<std::size_t>(k)].Value(tau, deriv, duration_s_);
  }
  return v;
}

double Trajectory::X(double t_s) const { return Cart(t_s, 0); }
double Trajectory::V(double t_s) const { return Cart(t_s, 1); }
double Trajectory::A(double t_s) const { return Cart(t_s, 2); }

double Trajectory::Sample(const std::vector<double>& v, double t_s) const {
  if (v.empty()) return 0.0;
  const double pos = (t_s - t0_s_) / ts_s_;
  if (pos <= 0.0) return v.front();
  const auto last = static_cast<double>(v.size() - 1);
  if (pos >= last) return v.back();
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return v[i] + f * (v[i + 1] - v[i]);
}

double Trajectory::Phi(double t_s) const { return Sample(phi_, t_s); }
double Trajectory::Omega(double t_s) const { return Sample(omega_, t_s); }
double Trajectory::Alpha(double t_s) const {
  if (t_s >= end_s()) return 0.0;  // at rest at the end (upright or hanging equilibrium)
  return Sample(alpha_, t_s);
}

Command Trajectory::CommandAt(double t_s, double ts_s) const {
  Command c;
  c.u_m_s = V(t_s);
  c.u_dot_m_s2 = (V(t_s + ts_s) - c.u_m_s) / ts_s;
  return c;
}

Trajectory DesignTrajectory(const PendulumParams& params, const TrajectorySpec& spec) {
  params.Validate();
  spec.Validate();
  Problem pr;
  pr.pp = params;
  pr.spec = spec;
  pr.free = Shapes(spec.shape_functions);
  if (spec.free_end_position) pr.free.push_back(SetPoint());
  const auto np = static_cast<Eigen::Index>(pr.free.size());

  // Quadratic objective ½pᵀHp + gᵀp from quadrature on a grid (trapezoid rule).
  const int grid = 600;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(np, np);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(np);
  for (int i = 0; i <= grid; ++i) {
    const double w = (i == 0 || i == grid ? 0.5 : 1.0) / grid;
    const double t = spec.t0_s + spec.duration_s * i / grid;
    Eigen::VectorXd bx(np), ba(np);
    for (Eigen::Index k = 0; k < np; ++k) {
      bx[k] = pr.Free(static_cast<std::size_t>(k), t, 0);
      ba[k] = pr.Free(static_cast<std::size_t>(k), t, 2);
    }
    const double x0 = pr.BaseX(t, 0) - spec.x_centre_m;
    const double a0 = pr.BaseX(t, 2);
    H += 2.0 * w * (spec.range_weight * bx * bx.transpose() + spec.accel_weight * ba * ba.transpose());
    g += 2.0 * w * (spec.range_weight * x0 * bx + spec.accel_weight * a0 * ba);
  }
  H += 2.0 * spec.param_weight * Eigen::MatrixXd::Identity(np, np);

  Eigen::VectorXd p = Eigen::VectorXd::Zero(np);
  DesignReport rep;
  double err = 0.0;
  for (int step = 1; step <= spec.continuation_steps; ++step) {
    const double lambda = static_cast<double>(step) / spec.continuation_steps;
    const double phi_t = spec.phi_start_rad + lambda * (spec.phi_end_rad - spec.phi_start_rad);
    const double om_t = spec.omega_start_rad_s + lambda * (spec.omega_end_rad_s - spec.omega_start_rad_s);
    const bool last = step == spec.continuation_steps;
    const double tol = last ? spec.tolerance : 1e-6;
    bool done = false;
    ShotResult shot = Shoot(pr, p);
    for (int it = 0; it < spec.max_iterations; ++it) {
      Eigen::Vector2d c(shot.phi_end - phi_t, shot.omega_end - om_t);
      err = c.cwiseAbs().sum();
      // KKT system of the SQP step: min ½δᵀHδ + (Hp+g)ᵀδ  s.t.  Jδ = −c.
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(np + 2, np + 2);
      K.topLeftCorner(np, np) = H;
      K.topRightCorner(np, 2) = shot.jac.transpose();
      K.bottomLeftCorner(2, np) = shot.jac;
      Eigen::VectorXd rhs(np + 2);
      rhs.head(np) = -(H * p + g);
      rhs.tail(2) = -c;
      const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
      const Eigen::VectorXd delta = sol.head(np);
      if (!delta.allFinite()) break;
      ++rep.iterations;
      const bool small = delta.lpNorm<Eigen::Infinity>() < 1e-9 * (1.0 + p.lpNorm<Eigen::Infinity>());
      if (err < tol && (small || !last)) {
        done = true;
        break;
      }
      // Take the SQP step when it lowers the boundary error; otherwise a pure feasibility step
      // (minimum-norm in the H metric, δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹c) with back-tracking.
      Eigen::VectorXd trial = p + delta;
      ShotResult trial_shot = Shoot(pr, trial);
      auto error_of = [&](const ShotResult& r) {
        return std::abs(r.phi_end - phi_t) + std::abs(r.omega_end - om_t);
      };
      double e = error_of(trial_shot);
      if (!(std::isfinite(e) && (e < err || e < 0.1 * tol))) {
        const Eigen::MatrixXd hinv_jt = H.ldlt().solve(shot.jac.transpose());
        const Eigen::VectorXd feas = -hinv_jt * (shot.jac * hinv_jt).fullPivLu().solve(c);
        double alpha = 1.0;
        for (int h = 0; h < 16; ++h) {
          trial = p + alpha * feas;
          trial_shot = Shoot(pr, trial);
          e = error_of(trial_shot);
          if (std::isfinite(e) && e < err * (1.0 - 1e-4 * alpha)) break;
          alpha *= 0.5;
        }
      }
      p = trial;
      shot = trial_shot;
      if (last && it + 1 == spec.max_iterations && e < spec.tolerance) {
        err = e;
        done = true;  // feasible; the objective is as good as the iterations allowed
      }
    }
    if (!done) {
      std::ostringstream s;
      s << spec.name << ": the boundary-value problem did not converge (continuation step " << step
        << "/" << spec.continuation_steps << ", end angle target " << phi_t
        << " rad, boundary error " << err << " after " << spec.max_iterations
        << " iterations); try more shape_functions or continuation_steps";
      throw DesignError(s.str());
    }
  }
  rep.converged = true;
  rep.boundary_error = err;

  Trajectory tr;
  tr.t0_s_ = spec.t0_s;
  tr.duration_s_ = spec.duration_s;
  tr.x_start_m_ = spec.x_start_m;
  tr.x_step_m_ = spec.x_end_m - spec.x_start_m;
  tr.ts_s_ = spec.ts_s;
  Eigen::Index nshape = spec.shape_functions;
  tr.params_ = p.head(nshape);
  if (spec.free_end_position) tr.x_step_m_ += p[nshape];

  // Nominal pole trajectory, sampled every Ts.
  using State = std::array<double, 2>;
  State y{spec.phi_start_rad, spec.omega_start_rad_s};
  auto rhs = [&](const State& s, State& ds, double t) {
    ds[0] = s[1];
    ds[1] = PoleAcceleration(params, s[0], s[1], tr.A(t));
  };
  boost::numeric::odeint::runge_kutta4<State> stepper;
  const int steps = static_cast<int>(std::lround(spec.duration_s / spec.ts_s));
  const double h = spec.duration_s / steps;
  tr.ts_s_ = h;
  for (int i = 0; i <= steps; ++i) {
    const double t = spec.t0_s + i * h;
    tr.phi_.push_back(y[0]);
    tr.omega_.push_back(y[1]);
    tr.alpha_.push_back(PoleAcceleration(params, y[0], y[1], tr.A(t)));
    rep.peak_omega_rad_s = std::max(rep.peak_omega_rad_s, std::abs(y[1]));
    if (i < steps) {
      // Four sub-steps per Ts for the sampled nominal.
      for (int k = 0; k < 4; ++k) stepper.do_step(rhs, y, t + k * h / 4, h / 4);
    }
  }
  rep.x_min_m = rep.x_max_m = tr.X(spec.t0_s);
  for (int i = 0; i <= 4 * steps; ++i) {
    const double t = spec.t0_s + i * h / 4;
    const double x = tr.X(t);
    rep.x_min_m = std::min(rep.x_min_m, x);
    rep.x_max_m = std::max(rep.x_max_m, x);
    rep.peak_velocity_m_s = std::max(rep.peak_velocity_m_s, std::abs(tr.V(t)));
    rep.peak_accel_m_s2 = std::max(rep.peak_accel_m_s2, std::abs(tr.A(t)));
  }
  tr.report_ = rep;
  const double limit = spec.rail_half_length_m - spec.margin_m;
  if (rep.x_min_m < -limit || rep.x_max_m > limit) {
    std::ostringstream s;
    s << spec.name << ": refused, the cart range [" << rep.x_min_m << ", " << rep.x_max_m
      << "] m leaves the rail ±" << spec.rail_half_length_m << " m with margin " << spec.margin_m
      << " m";
    throw DesignError(s.str());
  }
  return tr;
}

}  // namespace derivlab::pendulum

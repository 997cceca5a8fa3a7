#include "derivlab/estimator/kalman.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {
namespace {

double Factorial(int k) {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

// Φ on the scaled states for u = dt/Ts (the same formula as KalmanTransition with dt = u).
Eigen::MatrixXd Phi(int r, double u) { return KalmanTransition(r, u); }
// Q on the scaled, r_var-normalised states: λ·Q₁(u), λ = q·Ts^(2r−1)/r_var.
Eigen::MatrixXd ScaledQ(int r, double lambda, double u) { return KalmanProcessNoise(r, lambda, u); }
double Lambda(const DifferentiatorSpec& s) {
  return s.q * std::pow(s.ts_s, 2 * s.chain_order - 1) / s.r_var;
}

// Σ_k Aᵏ M Aᵏᵀ by doubling (spectral radius of A below 1).
Eigen::MatrixXd Lyapunov(Eigen::MatrixXd a, Eigen::MatrixXd m) {
  for (int it = 0; it < 80; ++it) {
    const Eigen::MatrixXd add = a * m * a.transpose();
    m += add;
    a = a * a;
    if (add.cwiseAbs().maxCoeff() <= 1e-17 * m.cwiseAbs().maxCoeff() &&
        a.cwiseAbs().maxCoeff() < 1e-9) {
      break;
    }
  }
  return 0.5 * (m + m.transpose());
}

// Joseph-form measurement update of the normalised covariance (r_var = 1), H = e₀ᵀ; returns K.
template <class M>
auto Update(M& p) {
  using V = decltype(p.col(0).eval());
  const int r = static_cast<int>(p.rows());
  const V k = p.col(0) / (p(0, 0) + 1.0);
  M a = M::Identity(r, r);
  a.col(0) -= k;
  p = a * p * a.transpose() + k * k.transpose();
  const M sym = 0.5 * (p + p.transpose());
  p = sym;
  return k;
}

// Φ̃(u) and λ·Q₁(u) into fixed-capacity matrices (no allocation).
template <class M>
void FillPhi(M& phi, int r, double u) {
  double c[kMaxOrder + 1];
  c[0] = 1.0;
  for (int m = 1; m < r; ++m) c[m] = c[m - 1] * u / m;
  phi.setZero(r, r);
  for (int a = 0; a < r; ++a) {
    for (int b = a; b < r; ++b) phi(a, b) = c[b - a];
  }
}
template <class M>
void FillQ(M& q, int r, double lambda, double u) {
  double inv_fact[kMaxOrder + 1];
  inv_fact[0] = 1.0;
  for (int m = 1; m < r; ++m) inv_fact[m] = inv_fact[m - 1] / m;
  double pw[2 * kMaxOrder + 2];
  pw[0] = 1.0;
  for (int m = 1; m < 2 * r; ++m) pw[m] = pw[m - 1] * u;
  q.resize(r, r);
  for (int a = 0; a < r; ++a) {
    for (int b = 0; b < r; ++b) {
      const int p = 2 * r - 1 - a - b;
      q(a, b) = lambda * pw[p] * inv_fact[r - 1 - a] * inv_fact[r - 1 - b] / p;
    }
  }
}

// The r×r steady state in scaled, normalised coordinates.
struct ScaledSteady {
  Eigen::MatrixXd pred, filt;
  Eigen::VectorXd k;
};

ScaledSteady SolveScaled(int r, double lambda) {
  const Eigen::MatrixXd phi = Phi(r, 1.0);
  const Eigen::MatrixXd q = ScaledQ(r, lambda, 1.0);
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(r, r);
  // Structure-preserving doubling for X = Aᵀ X (I + G X)⁻¹ A + Hq with A = Φᵀ, G = HᵀH, Hq = Q:
  // the filter's a-priori Riccati equation P = Φ P (I + G P)⁻¹ Φᵀ + Q.
  Eigen::MatrixXd a = phi.transpose();
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(r, r);
  g(0, 0) = 1.0;
  Eigen::MatrixXd h = q;
  for (int it = 0; it < 100; ++it) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> w(id + g * h);
    const Eigen::MatrixXd w_a = w.solve(a);
    const Eigen::MatrixXd w_g = w.solve(g);
    const Eigen::MatrixXd h_next = h + a.transpose() * h * w_a;
    g = g + a * w_g * a.transpose();
    a = a * w_a;
    const double change = (h_next - h).cwiseAbs().maxCoeff();
    h = 0.5 * (h_next + h_next.transpose());
    g = 0.5 * (g + g.transpose());
    if (change <= 1e-15 * h.cwiseAbs().maxCoeff()) break;
  }
  // Polish with plain Riccati steps (a contraction near the fixed point).
  Eigen::MatrixXd pred = h;
  Eigen::MatrixXd filt = pred;
  for (int it = 0; it < 200; ++it) {
    filt = pred;
    Update(filt);
    Eigen::MatrixXd next = phi * filt * phi.transpose() + q;
    next = 0.5 * (next + next.transpose());
    const double change = (next - pred).cwiseAbs().maxCoeff();
    pred = next;
    if (change <= 1e-16 * pred.cwiseAbs().maxCoeff()) break;
  }
  ScaledSteady s;
  s.pred = pred;
  s.filt = pred;
  s.k = Update(s.filt);
  return s;
}

// Physical covariance from a scaled, normalised one: P_ab = r_var·P̃_ab / Ts^(a+b).
Eigen::MatrixXd Unscale(const Eigen::MatrixXd& p, double ts, double r_var) {
  Eigen::MatrixXd out = p;
  for (int a = 0; a < p.rows(); ++a) {
    for (int b = 0; b < p.cols(); ++b) out(a, b) *= r_var / std::pow(ts, a + b);
  }
  return out;
}

}  // namespace

Eigen::MatrixXd KalmanTransition(int r, double dt_s) {
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(r, r);
  for (int a = 0; a < r; ++a) {
    for (int b = a; b < r; ++b) phi(a, b) = std::pow(dt_s, b - a) / Factorial(b - a);
  }
  return phi;
}

Eigen::MatrixXd KalmanProcessNoise(int r, double q, double dt_s) {
  Eigen::MatrixXd out(r, r);
  for (int a = 0; a < r; ++a) {
    for (int b = 0; b < r; ++b) {
      const int p = 2 * r - 1 - a - b;
      out(a, b) = q * std::pow(dt_s, p) / (Factorial(r - 1 - a) * Factorial(r - 1 - b) * p);
    }
  }
  return out;
}

KalmanSteady KalmanSteadyState(const DifferentiatorSpec& spec) {
  DifferentiatorSpec s = spec;
  s.family = Family::kKalman;
  s.deriv = 0;  // the steady state does not depend on j
  CheckedFor(Family::kKalman, s);
  const int r = s.chain_order;
  const ScaledSteady sc = SolveScaled(r, Lambda(s));
  KalmanSteady out;
  out.p_predicted = Unscale(sc.pred, s.ts_s, s.r_var);
  out.p_filtered = Unscale(sc.filt, s.ts_s, s.r_var);
  out.gain.resize(r);
  for (int a = 0; a < r; ++a) out.gain[a] = sc.k[a] / std::pow(s.ts_s, a);
  out.std = out.p_filtered.diagonal().cwiseSqrt();
  // F = (I − K H) Φ on the scaled states.
  Eigen::MatrixXd ikh = Eigen::MatrixXd::Identity(r, r);
  ikh.col(0) -= sc.k;
  const Eigen::MatrixXd f = ikh * Phi(r, 1.0);
  out.p_noise = Unscale(Lyapunov(f, sc.k * sc.k.transpose()), s.ts_s, s.r_var);
  out.noise_std = out.p_noise.diagonal().cwiseSqrt();
  return out;
}

std::unique_ptr<Differentiator> MakeKalman(const DifferentiatorSpec& spec) {
  return std::make_unique<KalmanDifferentiator>(spec);
}

KalmanDifferentiator::KalmanDifferentiator(const DifferentiatorSpec& spec) : spec_(spec) {
  CheckedFor(Family::kKalman, spec_);
  r_ = spec_.chain_order;
  Rebuild();
}

void KalmanDifferentiator::Rebuild() {
  steady_ = KalmanSteadyState(spec_);
  lambda_ = Lambda(spec_);
  const ScaledSteady sc = SolveScaled(r_, lambda_);
  steady_diag_ = sc.filt.diagonal();
  FillPhi(phi1_, r_, 1.0);
  FillQ(q1_, r_, lambda_, 1.0);
}

void KalmanDifferentiator::Reset() {
  initialised_ = false;
  converged_ = false;
  start_t_.clear();
  start_y_.clear();
  last_t_.reset();
  samples_ = 0;
  current_ = Estimate{};
  current_valid_ = false;
}

void KalmanDifferentiator::Reconfigure(const DifferentiatorSpec& spec) {
  CheckedFor(Family::kKalman, spec);  // throws, leaving the old spec in force
  if (spec.chain_order != r_) {
    Reset();
  } else if (initialised_) {
    // Re-express the state and covariance on the new Ts and r_var.
    for (int a = 0; a < r_; ++a) {
      const double f = std::pow(spec.ts_s / spec_.ts_s, a);
      z_[a] *= f;
      for (int b = 0; b < r_; ++b) {
        p_(a, b) *= f * std::pow(spec.ts_s / spec_.ts_s, b) * spec_.r_var / spec.r_var;
      }
    }
  }
  spec_ = spec;
  r_ = spec.chain_order;
  Rebuild();
  ++counters_.reconfigurations;
  current_valid_ = false;
}

Refusal KalmanDifferentiator::Push(double t_s, double y) {
  const Refusal refusal = CheckSample(t_s, y, last_t_);
  if (CountRefusal(refusal, counters_)) return refusal;
  if (last_t_ && t_s - *last_t_ > 1.5 * spec_.ts_s) ++counters_.gaps;
  ++counters_.accepted;
  ++samples_;
  current_valid_ = false;
  if (!initialised_) {
    start_t_.push_back(t_s);
    start_y_.push_back(y);
    last_t_ = t_s;
    if (static_cast<int>(start_t_.size()) == r_) Initialise();
    return Refusal::kNone;
  }
  const double dt = t_s - *last_t_;
  last_t_ = t_s;
  Step(dt, y);
  return Refusal::kNone;
}

void KalmanDifferentiator::Initialise() {
  // Scaled times s_k = (t_k − t_{r−1})/Ts ≤ 0 and the interpolation y_k = Σ_a z_a s_k^a / a!.
  const int r = r_;
  const double ts = spec_.ts_s;
  std::vector<double> s(r);
  for (int k = 0; k < r; ++k) s[k] = (start_t_[k] - start_t_[r - 1]) / ts;
  Eigen::MatrixXd v(r, r);
  for (int k = 0; k < r; ++k) {
    for (int a = 0; a < r; ++a) v(k, a) = std::pow(s[k], a) / Factorial(a);
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(v);
  const Eigen::MatrixXd w = lu.inverse();
  const Eigen::Map<const Eigen::VectorXd> y(start_y_.data(), r);
  z_ = w * y;
  // C_kl = λ ∫_{max(s_k, s_l)}^0 (σ−s_k)^(r−1) (σ−s_l)^(r−1) dσ / ((r−1)!)², the covariance of
  // the process noise's contribution e_k = −∫_{s_k}^0 (s_k−σ)^(r−1)/(r−1)! w̃(σ) dσ to sample k.
  const double lambda = Lambda(spec_);
  const int m = r - 1;
  Eigen::MatrixXd c = Eigen::MatrixXd::Identity(r, r);  // + the measurement noise, var 1
  for (int k = 0; k < r; ++k) {
    for (int l = 0; l < r; ++l) {
      const double lo = std::max(s[k], s[l]);
      // Coefficients of (σ−s_k)^m (σ−s_l)^m in powers of σ, then ∫_lo^0 σ^p dσ = −lo^(p+1)/(p+1).
      std::vector<double> pk(m + 1), pl(m + 1);
      for (int i = 0; i <= m; ++i) {
        const double binom = Factorial(m) / (Factorial(i) * Factorial(m - i));
        pk[i] = binom * std::pow(-s[k], m - i);
        pl[i] = binom * std::pow(-s[l], m - i);
      }
      double integral = 0.0;
      for (int i = 0; i <= m; ++i) {
        for (int j = 0; j <= m; ++j) {
          integral += pk[i] * pl[j] * (-std::pow(lo, i + j + 1) / (i + j + 1));
        }
      }
      c(k, l) += lambda * integral / (Factorial(m) * Factorial(m));
    }
  }
  p_ = w * c * w.transpose();
  p_ = 0.5 * (p_ + p_.transpose());
  initialised_ = true;
  start_t_.clear();
  start_y_.clear();
  if ((p_.diagonal().array() <= 2.0 * steady_diag_.array()).all()) converged_ = true;
}

void KalmanDifferentiator::Step(double dt_s, double y) {
  const double u = dt_s / spec_.ts_s;
  Mat phi_u, q_u;
  const Mat* phi = &phi1_;
  const Mat* q = &q1_;
  if (std::abs(u - 1.0) > 1e-9) {
    FillPhi(phi_u, r_, u);
    FillQ(q_u, r_, lambda_, u);
    phi = &phi_u;
    q = &q_u;
  }
  const Vec predicted = *phi * z_;
  z_ = predicted;
  const Mat p_pred = *phi * p_ * phi->transpose() + *q;
  p_ = p_pred;
  const double innovation = y - z_[0];
  const Vec k = Update(p_);
  z_ += k * innovation;
  if (!converged_ && (p_.diagonal().array() <= 2.0 * steady_diag_.array()).all()) {
    converged_ = true;
  }
}

const Estimate& KalmanDifferentiator::Current() {
  if (current_valid_) return current_;
  current_.order = r_ - 1;
  current_.samples = static_cast<int>(std::min<long long>(samples_, INT_MAX));
  current_.t_s = current_.newest_t_s = last_t_.value_or(0.0);
  current_.d.fill(std::numeric_limits<double>::quiet_NaN());
  if (!initialised_ || !converged_) {
    current_.status = EstimateStatus::kNotReady;
  } else {
    for (int a = 0; a < r_; ++a) current_.d[a] = z_[a] / std::pow(spec_.ts_s, a);
    const bool within = (p_.diagonal().array() <= 2.0 * steady_diag_.array()).all();
    current_.status = within ? EstimateStatus::kReady : EstimateStatus::kDegraded;
    if (!within) ++counters_.degraded_estimates;
  }
  current_valid_ = true;
  return current_;
}

Eigen::MatrixXd KalmanDifferentiator::Covariance() const {
  if (!initialised_) return {};
  return Unscale(p_, spec_.ts_s, spec_.r_var);
}

Eigen::VectorXd KalmanDifferentiator::State() const {
  if (!initialised_) return {};
  Eigen::VectorXd x = z_;
  for (int a = 0; a < r_; ++a) x[a] /= std::pow(spec_.ts_s, a);
  return x;
}

std::optional<std::vector<double>> KalmanDifferentiator::ImpulseResponse(int max_taps) const {
  const ScaledSteady sc = SolveScaled(r_, Lambda(spec_));
  Eigen::MatrixXd f = Eigen::MatrixXd::Identity(r_, r_);
  f.col(0) -= sc.k;
  f = f * Phi(r_, 1.0);
  const int j = spec_.deriv;
  const double unit = 1.0 / std::pow(spec_.ts_s, j);
  std::vector<double> h;
  Eigen::VectorXd s = sc.k;
  double peak = 0.0;
  for (int k = 0; k < max_taps; ++k) {
    h.push_back(s[j] * unit);
    const double size = s.cwiseAbs().maxCoeff();
    peak = std::max(peak, size);
    if (size < 1e-12 * peak) break;
    s = f * s;
  }
  return h;
}

}  // namespace derivlab::estimator

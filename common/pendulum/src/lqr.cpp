#include "derivlab/pendulum/lqr.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace derivlab::pendulum {
namespace {

/// Solves AᵀX + XA + C = 0 for X (A n×n), by the Kronecker form (I⊗Aᵀ + Aᵀ⊗I)vec(X) = −vec(C).
Eigen::MatrixXd Lyapunov(const Eigen::MatrixXd& a, const Eigen::MatrixXd& c) {
  const Eigen::Index n = a.rows();
  const Eigen::MatrixXd at = a.transpose();
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      big.block(i * n, j * n, n, n) += id(i, j) * at;  // I ⊗ Aᵀ
      big.block(i * n, j * n, n, n) += at(i, j) * id;  // Aᵀ ⊗ I
    }
  const Eigen::VectorXd vc = Eigen::Map<const Eigen::VectorXd>(c.data(), n * n);
  const Eigen::VectorXd vx = big.fullPivLu().solve(-vc);
  Eigen::MatrixXd x = Eigen::Map<const Eigen::MatrixXd>(vx.data(), n, n);
  return 0.5 * (x + x.transpose());
}

double CareResidual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g, const Eigen::MatrixXd& q,
                    const Eigen::MatrixXd& x) {
  const Eigen::MatrixXd res = a.transpose() * x + x * a - x * g * x + q;
  return res.norm() / std::max(q.norm(), 1e-300);
}

}  // namespace

LinearModel UprightModel(const PendulumParams& p) {
  p.Validate();
  LinearModel m;
  m.a.setZero();
  m.a(0, 1) = 1.0;
  m.a(2, 3) = 1.0;
  m.a(3, 2) = p.g_m_s2 * p.l_m / p.j_over_m_m2;
  m.a(3, 3) = -p.d_per_s;
  m.b << 0.0, 1.0, 0.0, -p.l_m / p.j_over_m_m2;
  return m;
}

CareSolution SolveCare(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Eigen::MatrixXd& q,
                       const Eigen::MatrixXd& r) {
  const Eigen::Index n = a.rows();
  if (a.cols() != n || b.rows() != n || q.rows() != n || q.cols() != n || r.rows() != b.cols() ||
      r.cols() != b.cols()) {
    throw std::invalid_argument("SolveCare: mismatched matrix sizes");
  }
  Eigen::LLT<Eigen::MatrixXd> rllt(r);
  if (rllt.info() != Eigen::Success) throw std::invalid_argument("SolveCare: R is not positive definite");
  const Eigen::MatrixXd g = b * rllt.solve(b.transpose());  // B R⁻¹ Bᵀ

  // Hamiltonian H = [A, −G; −Q, −Aᵀ]; X from sign(H): [W12; W22 + I] X = −[W11 + I; W21].
  Eigen::MatrixXd h(2 * n, 2 * n);
  h << a, -g, -q, -a.transpose();
  {
    Eigen::ComplexEigenSolver<Eigen::MatrixXd> es(h, false);
    for (Eigen::Index i = 0; i < 2 * n; ++i) {
      if (std::abs(es.eigenvalues()[i].real()) < 1e-10 * (1.0 + h.norm())) {
        throw std::runtime_error(
            "SolveCare: the Hamiltonian has an eigenvalue on the imaginary axis (the pair (A,B) is "
            "not stabilisable or (A,Q) not detectable)");
      }
    }
  }
  CareSolution sol;
  Eigen::MatrixXd z = h;
  for (int it = 0; it < 100; ++it) {
    const Eigen::MatrixXd zinv = z.partialPivLu().inverse();
    const double det = std::abs(z.partialPivLu().determinant());
    const double c = std::pow(det, -1.0 / static_cast<double>(2 * n));  // determinant scaling
    const Eigen::MatrixXd next = 0.5 * (c * z + zinv / c);
    ++sol.sign_iterations;
    const double change = (next - z).norm() / std::max(next.norm(), 1e-300);
    z = next;
    if (change < 1e-13) break;
  }
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << z.topRightCorner(n, n), z.bottomRightCorner(n, n) + id;
  rhs << z.topLeftCorner(n, n) + id, z.bottomLeftCorner(n, n);
  Eigen::MatrixXd x = lhs.colPivHouseholderQr().solve(-rhs);
  x = 0.5 * (x + x.transpose());

  // Newton-Kleinman refinement: (A − GX)ᵀX⁺ + X⁺(A − GX) + Q + XGX = 0.
  for (int it = 0; it < 20; ++it) {
    const double before = CareResidual(a, g, q, x);
    if (before < 1e-13) break;
    const Eigen::MatrixXd ac = a - g * x;
    const Eigen::MatrixXd xn = Lyapunov(ac, q + x * g * x);
    ++sol.newton_iterations;
    if (!xn.allFinite() || CareResidual(a, g, q, xn) >= before) break;
    x = xn;
  }
  sol.x = x;
  sol.k = rllt.solve(b.transpose() * x);
  sol.residual = CareResidual(a, g, q, x);
  const Eigen::VectorXcd poles = (a - b * sol.k).eigenvalues();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(poles[i].real() < 0.0)) {
      std::ostringstream s;
      s << "SolveCare: the result does not stabilise (closed-loop pole " << poles[i] << ")";
      throw std::runtime_error(s.str());
    }
  }
  if (!(sol.residual < 1e-8)) {
    std::ostringstream s;
    s << "SolveCare: relative residual " << sol.residual << " too large";
    throw std::runtime_error(s.str());
  }
  return sol;
}

void LqrWeights::Validate() const {
  for (auto [f, v] : {std::pair{"q_x", q_x}, {"q_v", q_v}, {"q_phi", q_phi}, {"q_omega", q_omega}}) {
    if (!std::isfinite(v) || v < 0.0) {
      std::ostringstream s;
      s << "lqr: " << f << " " << v << " must be >= 0 and finite";
      throw std::invalid_argument(s.str());
    }
  }
  if (!std::isfinite(r_accel) || r_accel <= 0.0) {
    std::ostringstream s;
    s << "lqr: r_accel " << r_accel << " must be > 0";
    throw std::invalid_argument(s.str());
  }
}

Eigen::RowVector4d UprightLqrGain(const PendulumParams& params, const LqrWeights& w) {
  w.Validate();
  const LinearModel m = UprightModel(params);
  Eigen::MatrixXd q = Eigen::Vector4d(w.q_x, w.q_v, w.q_phi, w.q_omega).asDiagonal();
  Eigen::MatrixXd r(1, 1);
  r(0, 0) = w.r_accel;
  const CareSolution sol = SolveCare(m.a, m.b, q, r);
  return sol.k.row(0);
}

}  // namespace derivlab::pendulum

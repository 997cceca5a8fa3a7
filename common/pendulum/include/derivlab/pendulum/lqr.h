#pragma once
/// @file
/// Linear-quadratic regulator for the upright pendulum: the linearised model of eq. (37)-(38)
/// about φ = 0 and a continuous-time algebraic Riccati equation (CARE) solver.

#include <Eigen/Dense>

#include "derivlab/pendulum/model.h"

namespace derivlab::pendulum {

/// ṡ = A·s + B·a for the state s = [x, ẋ, φ, φ'] and the input a = cart acceleration (m/s²),
/// linearised about the upright rest: φ'' = (m/J)(g·l·φ − l·a) − d·φ'.
struct LinearModel {
  Eigen::Matrix4d a;
  Eigen::Vector4d b;
};
/// The linearised upright model for `params`.
LinearModel UprightModel(const PendulumParams& params);

/// The solution of AᵀX + XA − XBR⁻¹BᵀX + Q = 0.
struct CareSolution {
  Eigen::MatrixXd x;          ///< the stabilising solution (symmetric, positive semi-definite)
  Eigen::MatrixXd k;          ///< the gain K = R⁻¹BᵀX (input a = −K·s)
  double residual = 0.0;      ///< ‖AᵀX + XA − XBR⁻¹BᵀX + Q‖_F / ‖Q‖_F
  int sign_iterations = 0;    ///< iterations of the matrix sign function
  int newton_iterations = 0;  ///< Newton-Kleinman refinement steps
};

/// Solves the CARE by the matrix sign function of the Hamiltonian (Roberts' method with
/// determinant scaling), refined by Newton-Kleinman steps (each a Lyapunov equation solved by
/// Kronecker products, fine for the small systems here). Throws std::invalid_argument for
/// mismatched sizes or an R that is not positive definite, std::runtime_error when the
/// Hamiltonian has eigenvalues on the imaginary axis (not stabilisable/detectable) or the result
/// does not satisfy the equation.
CareSolution SolveCare(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                       const Eigen::MatrixXd& q, const Eigen::MatrixXd& r);

/// State and input weights of the stabilising LQR.
struct LqrWeights {
  double q_x = 200.0;    ///< 1/m²
  double q_v = 10.0;     ///< s²/m²
  double q_phi = 500.0;  ///< 1/rad²
  double q_omega = 10.0; ///< s²/rad²
  double r_accel = 1.0;  ///< s⁴/m²
  /// Throws std::invalid_argument naming a negative or non-finite weight or r ≤ 0.
  void Validate() const;
};

/// The LQR gain K (a = −K·[x − x_ref, ẋ, φ, φ']) for the upright model.
Eigen::RowVector4d UprightLqrGain(const PendulumParams& params, const LqrWeights& weights);

}  // namespace derivlab::pendulum

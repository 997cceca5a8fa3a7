#include "derivlab/estimator/differentiator.h"

#include "derivlab/estimator/butterworth.h"
#include "derivlab/estimator/jacobi.h"
#include "derivlab/estimator/kalman.h"
#include "derivlab/estimator/least_squares_differentiator.h"
#include "derivlab/estimator/levant.h"

namespace derivlab::estimator {

std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorSpec& spec) {
  spec.Validate();
  switch (spec.family) {
    case Family::kLeastSquares: return MakeLeastSquares(spec);
    case Family::kJacobi: return MakeJacobi(spec);
    case Family::kKalman: return MakeKalman(spec);
    case Family::kLevant: return MakeLevant(spec);
    case Family::kButterworth: return MakeButterworth(spec);
  }
  throw std::invalid_argument("family " + std::to_string(static_cast<int>(spec.family)) + " is not known");
}

}  // namespace derivlab::estimator

#include "derivlab/estimator/least_squares_differentiator.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {
namespace {

const DifferentiatorSpec& Checked(const DifferentiatorSpec& spec) {
  if (spec.family != Family::kLeastSquares) {
    throw std::invalid_argument(std::string("ls: family ") + ToString(spec.family) +
                                " is not ls");
  }
  spec.Validate();
  return spec;
}

}  // namespace

StreamConfig LeastSquaresDifferentiator::ToStreamConfig(const DifferentiatorSpec& spec) {
  StreamConfig c;
  c.order = spec.order;
  c.n = spec.n;
  c.ts_s = spec.ts_s;
  c.at = spec.at;
  return c;
}

LeastSquaresDifferentiator::LeastSquaresDifferentiator(const DifferentiatorSpec& spec)
    : spec_(Checked(spec)), stream_(ToStreamConfig(spec_)) {}

void LeastSquaresDifferentiator::Reconfigure(const DifferentiatorSpec& spec) {
  Checked(spec);
  stream_.Reconfigure(ToStreamConfig(spec));
  spec_ = spec;
}

std::optional<std::vector<double>> LeastSquaresDifferentiator::ImpulseResponse(
    int max_taps) const {
  const Design design(DesignSpec{spec_.deriv, spec_.order, spec_.n, spec_.ts_s, spec_.at});
  std::vector<double> h(design.weights().rbegin(), design.weights().rend());  // newest first
  if (max_taps >= 0 && h.size() > static_cast<std::size_t>(max_taps)) h.resize(max_taps);
  return h;
}

std::unique_ptr<Differentiator> MakeLeastSquares(const DifferentiatorSpec& spec) {
  return std::make_unique<LeastSquaresDifferentiator>(spec);
}

}  // namespace derivlab::estimator

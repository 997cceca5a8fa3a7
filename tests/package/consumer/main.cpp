// Designs a first-derivative estimator from the installed derivlab and checks its weights:
// they sum to 0 (the derivative of a constant) and weigh the sample times to 1 (the derivative
// of t). Exit code 0 when both hold to 1e-9, 1 otherwise.
#include <cmath>
#include <cstdio>

#include "derivlab/estimator/design.h"
#include "derivlab/version.h"

int main() {
  const derivlab::estimator::Design design({.deriv = 1, .order = 2, .n = 20, .ts_s = 0.01});
  double sum = 0.0, slope = 0.0;
  for (std::size_t k = 0; k < design.weights().size(); ++k) {
    sum += design.weights()[k];
    slope += design.weights()[k] * static_cast<double>(k) * design.spec().ts_s;
  }
  std::printf("derivlab %s: %zu weights, sum %.3g, sum h_k t_k %.12g\n", derivlab::kVersion,
              design.weights().size(), sum, slope);
  return std::abs(sum) < 1e-9 && std::abs(slope - 1.0) < 1e-9 ? 0 : 1;
}

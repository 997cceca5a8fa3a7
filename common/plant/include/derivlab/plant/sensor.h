#pragma once
/// @file
/// The sensor model: y = Q(x + eta), eta ~ N(0, sigma^2) white, Q rounding to a quantum.

#include <cstdint>
#include <random>

namespace derivlab::plant {

class SensorModel {
 public:
  /// sigma >= 0 (0 = no noise), quantum >= 0 (0 = no quantisation); same seed -> same noise.
  SensorModel(double sigma, double quantum, std::uint64_t seed)
      : sigma_(sigma), quantum_(quantum), rng_(seed) {}
  /// One measurement of the true value `x`.
  double Measure(double x) {
    double y = sigma_ > 0 ? x + sigma_ * normal_(rng_) : x;
    if (quantum_ > 0) y = quantum_ * std::nearbyint(y / quantum_);
    return y;
  }

 private:
  double sigma_;
  double quantum_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace derivlab::plant

#include "derivlab/estimator/theory.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "derivlab/text/number.h"

namespace derivlab::estimator::theory {
namespace {

void Check(std::span<const double> h, double ts_s) {
  if (h.empty()) throw std::invalid_argument("theory: the impulse response is empty");
  if (!std::isfinite(ts_s) || ts_s <= 0.0) {
    throw std::invalid_argument("theory: ts_s " + text::Num(ts_s) + " is not positive");
  }
}

}  // namespace

double NoiseGain(std::span<const double> h) {
  if (h.empty()) throw std::invalid_argument("theory: the impulse response is empty");
  long double s = 0.0L;
  for (double v : h) s += static_cast<long double>(v) * v;
  return static_cast<double>(s);
}

double Moment(std::span<const double> h, double ts_s, int m) {
  Check(h, ts_s);
  if (m < 0) throw std::invalid_argument("theory: moment " + std::to_string(m) + " is negative");
  long double fact = 1.0L;
  for (int i = 2; i <= m; ++i) fact *= i;
  long double s = 0.0L;
  for (std::size_t k = 0; k < h.size(); ++k) {
    const long double lag = -static_cast<long double>(k) * ts_s;
    s += h[k] * std::pow(lag, m);
  }
  return static_cast<double>(s / fact);
}

double Delay(std::span<const double> h, double ts_s, int deriv) {
  Check(h, ts_s);
  if (deriv < 0) {
    throw std::invalid_argument("theory: deriv " + std::to_string(deriv) + " is negative");
  }
  const double gain = Moment(h, ts_s, deriv);
  if (gain == 0.0) {
    throw std::invalid_argument("theory: the response has no gain on x^(" +
                                std::to_string(deriv) + ") (moment " + std::to_string(deriv) +
                                " is 0)");
  }
  return -Moment(h, ts_s, deriv + 1) / gain;
}

std::complex<double> FrequencyResponse(std::span<const double> h, double ts_s,
                                       double omega_rad_s) {
  Check(h, ts_s);
  if (!std::isfinite(omega_rad_s)) {
    throw std::invalid_argument("theory: omega " + text::Num(omega_rad_s) + " is not finite");
  }
  std::complex<long double> s{0.0L, 0.0L};
  for (std::size_t k = 0; k < h.size(); ++k) {
    const double phase = -omega_rad_s * static_cast<double>(k) * ts_s;
    s += static_cast<long double>(h[k]) *
         std::complex<long double>(std::cos(phase), std::sin(phase));
  }
  return {static_cast<double>(s.real()), static_cast<double>(s.imag())};
}

std::complex<double> ResponseVsIdeal(std::span<const double> h, double ts_s, double omega_rad_s,
                                     int deriv) {
  if (deriv < 0) {
    throw std::invalid_argument("theory: deriv " + std::to_string(deriv) + " is negative");
  }
  if (omega_rad_s == 0.0) return {Moment(h, ts_s, deriv), 0.0};
  const std::complex<double> ideal = std::pow(std::complex<double>(0.0, omega_rad_s), deriv);
  return FrequencyResponse(h, ts_s, omega_rad_s) / ideal;
}

}  // namespace derivlab::estimator::theory

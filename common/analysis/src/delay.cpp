#include "derivlab/analysis/delay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace derivlab::analysis {

DelayMeasurement MeasureDelay(std::span<const double> truth, std::span<const double> estimate,
                              double ts_s, int max_shift) {
  if (truth.size() != estimate.size()) {
    throw std::invalid_argument("MeasureDelay: truth has " + std::to_string(truth.size()) +
                                " samples but the estimate " + std::to_string(estimate.size()));
  }
  if (!(ts_s > 0.0) || !std::isfinite(ts_s)) {
    throw std::invalid_argument("MeasureDelay: ts_s " + std::to_string(ts_s) +
                                " must be positive");
  }
  if (max_shift < 1) {
    throw std::invalid_argument("MeasureDelay: max_shift " + std::to_string(max_shift) +
                                " must be at least 1");
  }
  const auto size = static_cast<std::ptrdiff_t>(truth.size());
  // The fixed comparison set: every k whose estimate is finite and whose truth is finite for
  // all shifts, so that all costs average over the same samples and are comparable.
  std::vector<std::ptrdiff_t> ks;
  for (std::ptrdiff_t k = max_shift; k + max_shift < size; ++k) {
    if (!std::isfinite(estimate[k])) continue;
    bool ok = true;
    for (std::ptrdiff_t s = -max_shift; s <= max_shift && ok; ++s) ok = std::isfinite(truth[k - s]);
    if (ok) ks.push_back(k);
  }
  if (static_cast<std::ptrdiff_t>(ks.size()) < 2 * max_shift + 3) {
    throw std::invalid_argument("MeasureDelay: only " + std::to_string(ks.size()) +
                                " comparable samples for a search over ±" +
                                std::to_string(max_shift) + " samples");
  }
  std::vector<double> cost(2 * max_shift + 1);
  for (int s = -max_shift; s <= max_shift; ++s) {
    double sum = 0.0;
    for (std::ptrdiff_t k : ks) {
      const double e = estimate[k] - truth[k - s];
      sum += e * e;
    }
    cost[s + max_shift] = sum / static_cast<double>(ks.size());
  }
  int best = 0;
  for (int i = 1; i < static_cast<int>(cost.size()); ++i) {
    if (cost[i] < cost[best]) best = i;
  }
  DelayMeasurement m;
  m.best_shift = best - max_shift;
  m.samples = static_cast<int>(ks.size());
  m.rms_error = std::sqrt(cost[max_shift]);
  m.rms_error_aligned = std::sqrt(cost[best]);
  double refined = m.best_shift;
  if (best == 0 || best + 1 == static_cast<int>(cost.size())) {
    m.at_edge = true;
  } else {
    // Vertex of the parabola through (−1, c−), (0, c0), (+1, c+).
    const double cm = cost[best - 1], c0 = cost[best], cp = cost[best + 1];
    const double curvature = cm - 2.0 * c0 + cp;
    if (curvature > 0.0) refined += 0.5 * (cm - cp) / curvature;
  }
  m.delay_samples = refined;
  m.delay_s = refined * ts_s;
  return m;
}

}  // namespace derivlab::analysis

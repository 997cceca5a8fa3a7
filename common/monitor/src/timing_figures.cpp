#include "derivlab/monitor/timing_figures.h"

#include <cstdio>
#include <stdexcept>

namespace derivlab::monitor {

std::string TimingFigures::Summary() const {
  char buf[320];
  std::snprintf(buf, sizeof buf, "%s [%s]: n = %llu, p50 %.4g, p90 %.4g, p99 %.4g, p99.9 %.4g, max %.4g",
                quantity.c_str(), unit.c_str(), static_cast<unsigned long long>(count), p50, p90, p99, p999, max);
  std::string s = buf;
  if (steps.total() > 0) {
    std::snprintf(buf, sizeof buf, "; steps applied: %llu own command, %llu planned, %llu held, %llu with u = 0",
                  static_cast<unsigned long long>(steps.own), static_cast<unsigned long long>(steps.planned),
                  static_cast<unsigned long long>(steps.held), static_cast<unsigned long long>(steps.zero));
    s += buf;
  }
  return s;
}

TimingFigures FiguresOf(const std::string& quantity, const std::string& unit, double unit_s,
                        const LatencyStats& stats) {
  if (!(unit_s > 0.0)) throw std::invalid_argument("FiguresOf: unit_s " + std::to_string(unit_s) + " must be > 0");
  TimingFigures f;
  f.quantity = quantity;
  f.unit = unit;
  f.count = stats.count();
  f.p50 = stats.Percentile(50) / unit_s;
  f.p90 = stats.Percentile(90) / unit_s;
  f.p99 = stats.Percentile(99) / unit_s;
  f.p999 = stats.Percentile(99.9) / unit_s;
  f.max = stats.max_s() / unit_s;
  return f;
}

}  // namespace derivlab::monitor

#include "derivlab/analysis/chen_study.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/plot/plot.h"
#include "derivlab/text/number.h"

namespace derivlab::analysis {
namespace {

using text::Num;

[[noreturn]] void Refuse(const std::string& what) {
  throw std::invalid_argument("chen study: " + what);
}

estimator::StreamConfig StreamFor(const ChenStudySpec& spec, int order, int n) {
  estimator::StreamConfig cfg;
  cfg.order = order;
  cfg.n = n;
  cfg.ts_s = spec.ts_s;
  return cfg;
}

}  // namespace

int ChenStudySpec::WindowSamples() const {
  if (!std::isfinite(window_s) || window_s <= 0.0) Refuse("window_s " + Num(window_s) + " is not positive");
  return estimator::DesignSpec::SamplesForWindow(window_s, ts_s);
}

void ChenStudySpec::Validate() const {
  if (deriv < 0 || deriv > kChenMaxDeriv) {
    Refuse("deriv " + std::to_string(deriv) + " is outside 0.." + std::to_string(kChenMaxDeriv) +
           " (the derivatives of x1 known exactly)");
  }
  if (orders.empty()) Refuse("orders lists no order");
  if (!std::isfinite(ts_s) || ts_s <= 0.0) Refuse("ts_s " + Num(ts_s) + " is not positive");
  if (!std::isfinite(duration_s) || duration_s <= 0.0) {
    Refuse("duration_s " + Num(duration_s) + " is not positive");
  }
  if (!std::isfinite(noise_std) || noise_std < 0.0) Refuse("noise_std " + Num(noise_std) + " is below 0");
  const int n = WindowSamples();
  for (int m : orders) StreamFor(*this, m, n).AsDesign(deriv).Validate();
  if (window_s >= duration_s) {
    Refuse("window_s " + Num(window_s) + " is not shorter than duration_s " + Num(duration_s));
  }
  const double samples = duration_s / ts_s;
  if (samples > kChenStudyMaxSamples) {
    Refuse("duration_s " + Num(duration_s) + " at ts_s " + Num(ts_s) + " is " + Num(samples) +
           " samples, more than " + Num(kChenStudyMaxSamples));
  }
  if (std::round(samples) + 1.0 < static_cast<double>(ChenStudyMinSamples(n))) {
    Refuse("duration_s " + Num(duration_s) + " is too short to measure the delay of a " +
           Num(window_s) + " s window (need more than " + std::to_string(ChenStudyMinSamples(n)) +
           " samples)");
  }
  params.Validate();
}

ChenStudyResult RunChenStudy(const ChenStudySpec& spec) {
  spec.Validate();
  ChenStudyResult r;
  r.n = spec.WindowSamples();
  const std::vector<ChenSample> sim = SimulateChen(spec.params, spec.ts_s, spec.duration_s);
  const std::size_t count = sim.size();
  r.t_s.resize(count);
  r.x1.resize(count);
  r.truth.resize(count);
  r.measured.resize(count);
  const bool noisy = spec.noise_std > 0.0;
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, noisy ? spec.noise_std : 1.0);
  for (std::size_t k = 0; k < count; ++k) {
    r.t_s[k] = sim[k].t_s;
    r.x1[k] = sim[k].x1;
    r.truth[k] = sim[k].Derivative(spec.deriv);
    r.measured[k] = r.x1[k] + (noisy ? noise(rng) : 0.0);
  }
  // The delay search covers ±one window: M = j lags T/2, higher orders less.
  const int max_shift = r.n;
  for (int m : spec.orders) {
    ChenOrderResult o;
    o.order = m;
    const estimator::StreamConfig cfg = StreamFor(spec, m, r.n);
    o.predicted_delay_s = estimator::Design(cfg.AsDesign(spec.deriv)).DelayS();
    // The online estimator, one sample at a time, as a controller would run it.
    estimator::StreamingEstimator stream(cfg);
    o.estimate.assign(count, NAN);
    for (std::size_t k = 0; k < count; ++k) {
      const estimator::Estimate& e = stream.Update(r.t_s[k], r.measured[k]);
      if (e.ready()) o.estimate[k] = e.d[spec.deriv];
    }
    o.measured = MeasureDelay(r.truth, o.estimate, spec.ts_s, max_shift);
    r.orders.push_back(std::move(o));
  }
  return r;
}

void WriteChenStudyCsv(const std::filesystem::path& csv, const ChenStudySpec& spec,
                       const ChenStudyResult& result) {
  std::vector<std::string> names{"t", "x1", "truth"};
  std::vector<const std::vector<double>*> columns{&result.t_s, &result.x1, &result.truth};
  if (spec.noise_std > 0.0) {
    names.push_back("y");
    columns.push_back(&result.measured);
  }
  for (const auto& o : result.orders) {
    names.push_back("M" + std::to_string(o.order));
    columns.push_back(&o.estimate);
  }
  plot::WriteCsv(csv, names, columns);
}

void WriteChenStudyPng(const std::filesystem::path& png, const ChenStudySpec& spec,
                       const ChenStudyResult& result) {
  const int j = spec.deriv;
  const std::string dname = j == 0 ? "x_1" : j == 1 ? "dx_1/dt"
                                           : "d^" + std::to_string(j) + "x_1/dt^" + std::to_string(j);
  const std::size_t count = result.samples();
  plot::Figure fig;
  char title[256];
  std::snprintf(title, sizeof title,
                "Chen's oscillator: true %s and its least-squares estimates (Ts = %g s, T = %g s)",
                dname.c_str(), spec.ts_s, spec.window_s);
  fig.title = title;
  plot::Panel values{"true " + dname + " and estimates", "t [s]", dname, {}};
  values.series.push_back({"true", result.t_s, result.truth, false});
  plot::Panel errors{"estimate - true", "t [s]", "error", {}};
  // The zero line first, so each order keeps its colour in both panels.
  errors.series.push_back({"true (zero error)", result.t_s, std::vector<double>(count, 0.0), false});
  for (const auto& o : result.orders) {
    char label[96];
    std::snprintf(label, sizeof label, "M = %d (delay %.1f ms)", o.order, o.measured.delay_s * 1e3);
    values.series.push_back({label, result.t_s, o.estimate, false});
    std::vector<double> err(count);
    for (std::size_t k = 0; k < count; ++k) err[k] = o.estimate[k] - result.truth[k];
    errors.series.push_back({"M = " + std::to_string(o.order), result.t_s, err, false});
  }
  fig.panels = {values, errors};
  fig.height_px_per_panel = 450;
  plot::WritePng(png, fig);
}

}  // namespace derivlab::analysis

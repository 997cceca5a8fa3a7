#include "derivlab/analysis/design_assistant.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "derivlab/estimator/streaming.h"
#include "derivlab/plot/plot.h"
#include "derivlab/text/number.h"

namespace derivlab::analysis {
namespace {

using estimator::DesignError;
using estimator::kMaxOrder;

std::string Num(double v) { return text::Num(v, 10); }
std::string Fmt(double v) { return text::Num(v, 3); }

double Factorial(int k) {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

/// Geometric grid of whole windows from `lo` to `hi` (both included), `step` apart at least
/// (2 for a centred window, so its centre is a sample).
std::vector<int> WindowGrid(int lo, int hi, int step) {
  std::vector<int> grid;
  double v = lo;
  while (true) {
    int n = static_cast<int>(std::lround(v));
    n = lo + ((n - lo + step - 1) / step) * step;
    if (n > hi) break;
    if (grid.empty() || n > grid.back()) grid.push_back(n);
    v = std::max(v * 1.04, static_cast<double>(n + step));
  }
  if (grid.empty() || grid.back() != hi) grid.push_back(hi);
  return grid;
}

/// The smallest and largest window order `order` may use, or the reason it may use none.
struct WindowRange {
  int lo = 0, hi = 0;
  std::string none_why;
};

WindowRange RangeFor(const AssistantSpec& spec, int order, const estimator::EvalPoint& at) {
  WindowRange r;
  const bool centred = at.kind == estimator::EvalPoint::Kind::kCenter;
  r.lo = std::max(order, 1);
  if (centred && r.lo % 2 != 0) ++r.lo;
  r.hi = spec.max_n;
  if (centred && r.hi % 2 != 0) --r.hi;
  if (spec.use == DesignUse::kOnline && order == spec.deriv && spec.max_delay_s) {
    // Theorem 1: the delay T/2 = n·Ts/2 must stay within the tolerable delay.
    // In double until clamped to max_n: a long delay over a short Ts exceeds an int.
    const int by_delay = static_cast<int>(std::min(
        static_cast<double>(r.hi), std::floor(2.0 * *spec.max_delay_s / spec.ts_s + 1e-9)));
    r.hi = std::min(r.hi, by_delay);
    if (r.hi < r.lo) {
      r.none_why = "its delay T/2 stays within the tolerable " + Num(*spec.max_delay_s) +
                   " s only for n <= " + std::to_string(by_delay) + ", fewer than the " +
                   std::to_string(order + 1) + " samples it needs";
    }
  }
  if (r.none_why.empty() && r.hi < r.lo) {
    r.none_why = "the largest window searched (n = " + std::to_string(spec.max_n) +
                 ") is below the " + std::to_string(r.lo) + " intervals it needs";
  }
  return r;
}

bool Better(const Candidate& a, const Candidate& b) {
  return a.predicted_rms < b.predicted_rms * (1.0 - 1e-12);
}

std::string DerivName(int k) { return "|x^(" + std::to_string(k) + ")|"; }

}  // namespace

const char* ToString(DesignUse use) {
  switch (use) {
    case DesignUse::kClosedLoop: return "closed-loop";
    case DesignUse::kOnline: return "online";
    case DesignUse::kOffline: return "offline";
  }
  return "online";
}

DesignUse ParseDesignUse(std::string_view text) {
  for (DesignUse u : {DesignUse::kClosedLoop, DesignUse::kOnline, DesignUse::kOffline}) {
    if (text == ToString(u)) return u;
  }
  throw DesignError("use", std::string(text), "is not closed-loop, online or offline");
}

void AssistantSpec::Validate() const {
  if (deriv < 0 || deriv >= kMaxOrder) {
    throw DesignError("deriv", std::to_string(deriv),
                      "is outside 0.." + std::to_string(kMaxOrder - 1) +
                          " (the assistant needs an order above it)");
  }
  if (!std::isfinite(ts_s) || ts_s <= 0.0) throw DesignError("ts_s", Num(ts_s), "is not positive");
  if (!std::isfinite(sigma) || sigma < 0.0) {
    throw DesignError("sigma", Num(sigma), "is not a noise std >= 0");
  }
  if (max_delay_s) {
    if (use != DesignUse::kOnline) {
      throw DesignError("max_delay_s", Num(*max_delay_s),
                        std::string("applies to the online use only, not ") + ToString(use));
    }
    if (!std::isfinite(*max_delay_s) || *max_delay_s < 0.0) {
      throw DesignError("max_delay_s", Num(*max_delay_s), "is not a delay >= 0 s");
    }
  }
  for (const auto& [k, b] : bounds) {
    const std::string v = std::to_string(k) + ":" + Num(b);
    if (k <= deriv) {
      throw DesignError("bound", v,
                        "is on a derivative not above the estimated one, j = " +
                            std::to_string(deriv));
    }
    if (!std::isfinite(b) || b < 0.0) throw DesignError("bound", v, "is not a bound >= 0");
  }
  if (max_n < 1 || max_n > 10000000) {
    throw DesignError("max_n", std::to_string(max_n), "is outside 1..10^7");
  }
}

estimator::EvalPoint EvalPointFor(DesignUse use) {
  return use == DesignUse::kOffline ? estimator::EvalPoint::Center() : estimator::EvalPoint::End();
}

std::optional<Candidate> PredictCandidate(const AssistantSpec& spec, int order, int n,
                                          int* needed_bound) {
  estimator::DesignSpec ds;
  ds.deriv = spec.deriv;
  ds.order = order;
  ds.n = n;
  ds.ts_s = spec.ts_s;
  ds.at = EvalPointFor(spec.use);
  const estimator::Design design(ds);
  const int j = spec.deriv;
  const double tau = design.DelayS();
  const double window = ds.window_s();
  // Error coefficient of x^(K) against the truth τ earlier: the estimate is Σ μ_K x^(K)(t_e),
  // the truth x^(j)(t_e − τ) = Σ_K x^(K)(t_e)(−τ)^{K−j}/(K−j)!.
  auto coefficient = [&](int k) {
    return design.Moment(k) - std::pow(-tau, k - j) / Factorial(k - j);
  };
  int k = order + 1;
  double e = coefficient(k);
  // A vanishing term (M = j after its delay, the odd/even symmetry of a centred window) hands
  // the lead to the next one.
  if (std::abs(e) <= 1e-7 * std::pow(window, k - j) / Factorial(k - j)) {
    k = order + 2;
    e = coefficient(k);
  }
  if (needed_bound != nullptr) *needed_bound = k;
  const auto it = spec.bounds.find(k);
  if (it == spec.bounds.end()) return std::nullopt;
  Candidate c;
  c.order = order;
  c.n = n;
  c.window_s = window;
  c.bias = std::abs(e) * it->second;
  c.noise = design.PredictedStd(spec.sigma);  // σ·‖h‖, eq. (7), (14)
  c.predicted_rms = std::hypot(c.bias, c.noise);
  c.delay_s = tau;
  return c;
}

AssistantResult RunDesignAssistant(const AssistantSpec& spec) {
  spec.Validate();
  AssistantResult r;
  r.spec = spec;
  const int j = spec.deriv;
  const estimator::EvalPoint at = EvalPointFor(spec.use);
  const int min_order = spec.use == DesignUse::kClosedLoop ? j + 1 : j;

  switch (spec.use) {
    case DesignUse::kClosedLoop:
      r.why.push_back("closed-loop use: a delay inside the loop can destabilise it, so M = j = " +
                      std::to_string(j) + " (late by T/2) is out; M >= " + std::to_string(j + 1) +
                      " evaluated at the newest sample has no delay (Section IV)");
      break;
    case DesignUse::kOnline:
      r.why.push_back(
          spec.max_delay_s
              ? "online use with a tolerable delay of " + Num(*spec.max_delay_s) + " s: M = j = " +
                    std::to_string(j) + " is late by T/2 (Theorem 1), so it may use T <= " +
                    Num(2.0 * *spec.max_delay_s) + " s; M >= " + std::to_string(j + 1) +
                    " have no delay (Section IV)"
              : "online use with no tolerable delay given: any delay is accepted, M = j = " +
                    std::to_string(j) + " is late by T/2 (Theorem 1); M >= " +
                    std::to_string(j + 1) + " have no delay");
      r.why.push_back("an M = " + std::to_string(j) +
                      " estimate is judged against the true derivative T/2 earlier (the delay "
                      "is reported, not counted as error)");
      break;
    case DesignUse::kOffline:
      r.why.push_back("offline use: the window is centred on the instant it estimates, so no "
                      "order has a delay and the noise is the main concern (Section IV)");
      break;
  }

  std::map<int, std::string> edge_note;     // order → where its best lies, when on an edge
  std::map<int, std::vector<int>> missing;  // K → the orders that need it
  bool any = false;
  for (int m = j; m <= kMaxOrder; ++m) {
    OrderSearch o;
    o.order = m;
    o.at = at;
    if (m < min_order) {
      o.skipped_why = "M = " + std::to_string(m) + " has a delay of T/2, which closed-loop use "
                      "does not tolerate";
      r.orders.push_back(std::move(o));
      continue;
    }
    const WindowRange range = RangeFor(spec, m, at);
    if (!range.none_why.empty()) {
      o.skipped_why = "M = " + std::to_string(m) + ": " + range.none_why;
      r.orders.push_back(std::move(o));
      continue;
    }
    int k = 0;
    if (!PredictCandidate(spec, m, range.lo, &k)) {
      o.bias_deriv = k;
      o.skipped_why = "M = " + std::to_string(m) + " skipped: its bias is led by x^(" +
                      std::to_string(k) + ") and there is no bound B_" + std::to_string(k) +
                      " >= " + DerivName(k);
      missing[k].push_back(m);
      r.orders.push_back(std::move(o));
      continue;
    }
    o.bias_deriv = k;
    o.usable = true;
    const int step = at.kind == estimator::EvalPoint::Kind::kCenter ? 2 : 1;
    o.min_n = range.lo;
    o.max_n = range.hi;
    // The leading term is fixed by M, the use and the symmetry of the window, not by n; a
    // window whose term differs all the same (rounding at the vanishing threshold) predicts
    // an infinite error rather than a wrong one.
    auto at_n = [&](int n) {
      std::optional<Candidate> c = PredictCandidate(spec, m, n);
      if (!c) {
        c = Candidate{};
        c->order = m;
        c->n = n;
        c->window_s = n * spec.ts_s;
        c->bias = c->predicted_rms = std::numeric_limits<double>::infinity();
      }
      return *c;
    };
    double lowest = std::numeric_limits<double>::infinity();
    for (int n : WindowGrid(range.lo, range.hi, step)) {
      const Candidate c = at_n(n);
      o.curve.push_back(c);
      lowest = std::min(lowest, c.predicted_rms);
      // Past the minimum the bias, which only grows with T, dominates: the rest of the grid
      // cannot come back down.
      if (c.bias > c.noise && c.predicted_rms > 100.0 * lowest) break;
    }
    // The grid's best, refined to a whole window between its neighbours (ternary search on a
    // curve that has one minimum there).
    std::size_t b = 0;
    for (std::size_t i = 1; i < o.curve.size(); ++i) {
      if (Better(o.curve[i], o.curve[b])) b = i;
    }
    int lo = o.curve[b == 0 ? 0 : b - 1].n;
    int hi = o.curve[std::min(b + 1, o.curve.size() - 1)].n;
    while ((hi - lo) / step > 2) {
      const int m1 = lo + ((hi - lo) / (3 * step)) * step;
      const int m2 = hi - ((hi - lo) / (3 * step)) * step;
      if (Better(at_n(m2), at_n(m1))) {
        lo = m1;
      } else {
        hi = m2;
      }
    }
    o.best = o.curve[b];
    for (int n = lo; n <= hi; n += step) {
      const Candidate c = at_n(n);
      if (Better(c, o.best)) o.best = c;
    }
    o.best_at_edge = o.best.n == range.lo || o.best.n == range.hi;
    if (o.best.n == range.lo) {
      edge_note[m] = " (at the shortest window, n = " + std::to_string(range.lo) + ")";
    } else if (o.best.n == range.hi) {
      edge_note[m] = range.hi < spec.max_n - 1
                         ? " (at the longest window its delay allows)"
                         : " (at the longest window searched, n = " + std::to_string(range.hi) +
                               ": the bound may be loose or the signal nearly polynomial)";
    }
    any = true;
    r.orders.push_back(std::move(o));
  }

  if (!any) {
    std::string ks;
    for (const auto& [k, ms] : missing) {
      ks += (ks.empty() ? "" : ", ") + std::string("K = ") + std::to_string(k);
    }
    throw DesignError("bound", spec.bounds.empty() ? "(none given)" : std::to_string(spec.bounds.size()) + " given",
                      "leaves no order with the bound its bias needs" +
                          (ks.empty() ? std::string() : ": give a bound B_K >= |x^(K)| for " + ks));
  }

  const OrderSearch* best = nullptr;
  for (const OrderSearch& o : r.orders) {
    if (o.usable && (best == nullptr || Better(o.best, best->best))) best = &o;
  }
  r.recommended = best->best;
  const Candidate& rec = r.recommended;

  for (const OrderSearch& o : r.orders) {
    if (!o.usable) {
      r.why.push_back(o.skipped_why);
      continue;
    }
    const Candidate& c = o.best;
    r.why.push_back("M = " + std::to_string(o.order) + ": best T = " + Fmt(c.window_s) +
                    " s (n = " + std::to_string(c.n) + "), predicted RMS " + Fmt(c.predicted_rms) +
                    " = sqrt(bias " + Fmt(c.bias) + "^2 + noise " + Fmt(c.noise) +
                    "^2); the bias from " + DerivName(o.bias_deriv) + " <= " +
                    Fmt(spec.bounds.at(o.bias_deriv)) + " grows and the noise falls with T" +
                    edge_note[o.order]);
  }
  std::string rest;
  for (const OrderSearch& o : r.orders) {
    if (!o.usable || o.order == rec.order) continue;
    rest += (rest.empty() ? "" : ", ") + std::string("M = ") + std::to_string(o.order) + " " +
            Fmt(o.best.predicted_rms / rec.predicted_rms) + "x";
  }
  r.why.push_back("recommended M = " + std::to_string(rec.order) + ", T = " + Fmt(rec.window_s) +
                  " s: the smallest predicted RMS error, " + Fmt(rec.predicted_rms) +
                  (rest.empty() ? std::string(" (the only usable order)")
                                : " (the best of the other orders: " + rest + ")"));
  if (rec.delay_s > 0.0) {
    std::string late = "its estimate is late by T/2 = " + Fmt(rec.delay_s) + " s";
    const auto b = spec.bounds.find(j + 1);
    if (b != spec.bounds.end()) {
      late += "; against the present derivative it can be off by up to T/2 * " + DerivName(j + 1) +
              " = " + Fmt(rec.delay_s * b->second);
    }
    r.why.push_back(late);
  }
  r.why.push_back("the bias is that of a signal whose derivative stays at its bound, so a signal "
                  "that reaches it only now and then has a smaller actual error and a longer "
                  "best window");
  return r;
}

void WriteDesignAssistantCsv(const std::filesystem::path& csv, const AssistantResult& result) {
  std::vector<double> order, n, window, bias, noise, rms, delay;
  for (const OrderSearch& o : result.orders) {
    for (const Candidate& c : o.curve) {
      order.push_back(c.order);
      n.push_back(c.n);
      window.push_back(c.window_s);
      bias.push_back(c.bias);
      noise.push_back(c.noise);
      rms.push_back(c.predicted_rms);
      delay.push_back(c.delay_s);
    }
  }
  plot::WriteCsv(csv, {"order", "n", "window_s", "bias", "noise", "predicted_rms", "delay_s"},
                 {&order, &n, &window, &bias, &noise, &rms, &delay});
}

void WriteDesignAssistantPng(const std::filesystem::path& png, const AssistantResult& result) {
  const AssistantSpec& spec = result.spec;
  const Candidate& rec = result.recommended;
  plot::Figure fig;
  fig.title = "design assistant: derivative " + std::to_string(spec.deriv) + ", Ts = " +
              Fmt(spec.ts_s) + " s, sigma = " + Fmt(spec.sigma) + ", " + ToString(spec.use);
  plot::Panel all{"predicted RMS error against the window T (within 30x of the recommended)", "T [s]", "predicted RMS error", {}};
  all.log_x = all.log_y = true;
  plot::Panel parts{"M = " + std::to_string(rec.order) + ": bias and noise", "T [s]",
                    "error", {}};
  parts.log_x = parts.log_y = true;
  // Windows far from the recommendation only stretch the axes: the CSV has them all.
  auto shown = [&](const Candidate& c) {
    return c.window_s >= rec.window_s / 30 && c.window_s <= rec.window_s * 30;
  };
  for (const OrderSearch& o : result.orders) {
    if (!o.usable) continue;
    plot::Series s{"M = " + std::to_string(o.order), {}, {}, false};
    for (const Candidate& c : o.curve) {
      if (!shown(c)) continue;
      s.x.push_back(c.window_s);
      s.y.push_back(c.predicted_rms);
    }
    all.series.push_back(std::move(s));
    if (o.order != rec.order) continue;
    plot::Series b{"bias (derivative at its bound)", {}, {}, false}, n{"noise std", {}, {}, false},
        t{"predicted RMS", {}, {}, false};
    for (const Candidate& c : o.curve) {
      if (!shown(c)) continue;
      b.x.push_back(c.window_s);
      b.y.push_back(c.bias);
      n.x.push_back(c.window_s);
      n.y.push_back(c.noise);
      t.x.push_back(c.window_s);
      t.y.push_back(c.predicted_rms);
    }
    parts.series = {std::move(b), std::move(n), std::move(t)};
  }
  const plot::Series mark{"recommended M = " + std::to_string(rec.order) + ", T = " +
                              Fmt(rec.window_s) + " s",
                          {rec.window_s}, {rec.predicted_rms}, true};
  all.series.push_back(mark);
  parts.series.push_back(mark);
  fig.panels = {all, parts};
  plot::WritePng(png, fig);
}

std::vector<int> BoundOrdersFor(int deriv) {
  std::vector<int> ks;
  for (int k = deriv + 1; k <= kMaxOrder + 2; ++k) ks.push_back(k);
  return ks;
}

RecordingEstimate EstimateFromRecording(const std::vector<double>& y, double ts_s,
                                        const std::vector<int>& orders) {
  if (!std::isfinite(ts_s) || ts_s <= 0.0) {
    throw std::invalid_argument("recording: ts " + Num(ts_s) + " is not positive");
  }
  std::vector<double> v;
  v.reserve(y.size());
  for (double x : y) {
    if (std::isfinite(x)) v.push_back(x);
  }
  if (v.size() < 64) {
    throw std::invalid_argument("recording: " + std::to_string(v.size()) +
                                " finite samples, fewer than the 64 needed to estimate the noise");
  }
  RecordingEstimate r;
  // σ: the centre sample minus the centred cubic fit is Σ g_i y_i with g = e_centre − h; the
  // polynomial part of the signal cancels, and white noise leaves σ²·‖g‖².
  double best_sigma = std::numeric_limits<double>::infinity();
  std::string tried;
  for (int n : {8, 16, 32}) {
    if (static_cast<std::size_t>(n) + 1 > v.size()) continue;
    const estimator::Design fit(
        estimator::DesignSpec{0, 3, n, ts_s, estimator::EvalPoint::Center()});
    std::vector<double> g = fit.weights();
    for (double& x : g) x = -x;
    g[n / 2] += 1.0;
    double gg = 0.0;
    for (double x : g) gg += x * x;
    long double ss = 0.0L;
    std::size_t count = 0;
    for (std::size_t s = 0; s + n < v.size(); ++s) {
      double res = 0.0;
      for (int i = 0; i <= n; ++i) res += g[i] * v[s + i];
      ss += static_cast<long double>(res) * res;
      ++count;
    }
    const double sigma = std::sqrt(static_cast<double>(ss / count) / gg);
    tried += (tried.empty() ? "" : ", ") + Fmt(sigma) + " (n = " + std::to_string(n) + ")";
    best_sigma = std::min(best_sigma, sigma);
  }
  r.sigma = best_sigma;
  r.sigma_how = "sigma = " + Fmt(r.sigma) + ": the smallest RMS residual of a centred cubic fit "
                "(centre sample minus fit, divided by its noise gain) over windows of 8, 16, 32 "
                "intervals: " + tried;

  for (int k : orders) {
    if (k > kMaxOrder) {
      r.bound_how[k] = "not estimated: an order-" + std::to_string(k) +
                       " fit is above the supported " + std::to_string(kMaxOrder);
      continue;
    }
    bool found = false;
    for (int n = std::max(2 * k, 4); static_cast<std::size_t>(n) * 4 <= v.size(); n *= 2) {
      if (n % 2 != 0) ++n;
      const estimator::Design d(estimator::DesignSpec{k, k, n, ts_s, estimator::EvalPoint::Center()});
      const std::vector<double> est = estimator::FilterUniform(d, v);
      double peak = 0.0;
      for (double x : est) {
        if (std::isfinite(x)) peak = std::max(peak, std::abs(x));
      }
      const double noise = d.PredictedStd(r.sigma);
      if (peak > 0.0 && noise <= 0.1 * peak) {
        r.bounds[k] = kBoundSafetyFactor * peak;
        r.bound_how[k] = DerivName(k) + " <= " + Fmt(r.bounds[k]) + ": " + Fmt(kBoundSafetyFactor) +
                         " x the largest " + DerivName(k) + " = " + Fmt(peak) +
                         " of a centred order-" + std::to_string(k) + " fit over T = " +
                         Fmt(n * ts_s) + " s (its noise std " + Fmt(noise) + ")";
        found = true;
        break;
      }
    }
    if (!found) {
      r.bound_how[k] = "not estimated: no window up to a quarter of the recording brings the "
                       "noise of " + DerivName(k) + " below a tenth of its largest value";
    }
  }
  return r;
}

}  // namespace derivlab::analysis

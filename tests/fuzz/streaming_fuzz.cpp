// libFuzzer harness: StreamingEstimator on any sequence of samples (NaN and infinite times and
// values, duplicates, times going back, gaps, jitter, bursts closer than Ts) under any valid
// configuration, with a reconfiguration midway. Checks, sample by sample:
//   - PushMany gives bit for bit what Push then Current give (refusal, status, d, t_eval);
//   - a ready or degraded estimate has finite d[0..M] and t_s, its order M and >= M+1 samples;
//   - the counters add up: accepted + rejected = pushed.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "derivlab/estimator/streaming.h"
#include "fuzz_support.h"

namespace {

using namespace derivlab::estimator;
using derivlab::fuzz::Fail;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

StreamConfig ConsumeConfig(FuzzedDataProvider& p) {
  StreamConfig c;
  c.order = p.ConsumeIntegralInRange(0, kMaxOrder);
  c.n = p.ConsumeIntegralInRange(1, 80);
  const double ts[] = {1e-3, 0.01, 0.5, 1.0, 1e-6, 37.5};
  c.ts_s = ts[p.ConsumeIntegralInRange<std::size_t>(0, std::size(ts) - 1)];
  switch (p.ConsumeIntegralInRange(0, 3)) {
    case 0: c.at = EvalPoint::End(); break;
    case 1: c.at = EvalPoint::Center(); break;
    default: c.at = EvalPoint::At(p.ConsumeFloatingPointInRange(-0.5, 1.5) * c.n * c.ts_s); break;
  }
  c.history_samples = p.ConsumeIntegralInRange(0, 100);
  if (p.ConsumeBool()) c.max_samples_held = p.ConsumeIntegralInRange(1, 300);
  const double tol[] = {1e-6, 0.0, 0.1, 0.49};
  c.uniform_tolerance = tol[p.ConsumeIntegralInRange<std::size_t>(0, std::size(tol) - 1)];
  c.resync_interval = p.ConsumeIntegralInRange(0, 100);
  return c;
}

struct Samples {
  std::vector<double> t, y;
};

Samples ConsumeSamples(FuzzedDataProvider& p, double ts_s, double t0, std::size_t max) {
  Samples s;
  double t = t0;
  while (p.remaining_bytes() > 0 && s.t.size() < max) {
    const std::uint8_t op = p.ConsumeIntegral<std::uint8_t>();
    double tt;
    switch (op % 12) {
      case 0: case 1: case 2: case 3: tt = t + ts_s; break;                  // nominal
      case 4: tt = t + ts_s * (1 + (op / 12 - 10) * 1e-3); break;            // jitter
      case 5: tt = t + ts_s * (2 + op / 12); break;                          // a gap
      case 6: tt = t; break;                                                 // duplicate
      case 7: tt = t - ts_s * (1 + op / 12); break;                          // back in time
      case 8: tt = t + ts_s * 1e-3 * (1 + op / 12); break;                   // a burst
      case 9: tt = (op & 16) ? kNaN : ((op & 32) ? kInf : -kInf); break;     // not finite
      case 10: tt = t + ts_s * (0.5 + (op / 12) * 0.05); break;              // non-uniform
      default: tt = t + ts_s; break;
    }
    double y;
    const std::uint8_t kind = p.ConsumeIntegral<std::uint8_t>();
    if (kind == 255) {
      y = kNaN;
    } else if (kind == 254) {
      y = (p.ConsumeBool() ? kInf : -kInf);
    } else {
      y = p.ConsumeIntegral<std::int16_t>() * (kind < 128 ? 1e-3 : 30.0);  // |y| < 1e6
    }
    s.t.push_back(tt);
    s.y.push_back(y);
    if (std::isfinite(tt) && tt > t) t = tt;
  }
  return s;
}

bool SameBits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof a) == 0;
}

void CheckEstimate(const Estimate& e, const StreamConfig& c, std::size_t i) {
  if (!e.ready()) return;
  const std::string at = " at sample " + std::to_string(i);
  if (e.order != c.order) Fail("order differs from the configuration" + at);
  if (e.samples < c.order + 1) Fail("a fit on fewer than M+1 samples" + at);
  if (!std::isfinite(e.t_s) || !std::isfinite(e.newest_t_s)) Fail("non-finite time" + at);
  for (int k = 0; k <= e.order; ++k) {
    if (!std::isfinite(e.d[k])) Fail("non-finite d[" + std::to_string(k) + "] of a ready estimate" + at);
  }
}

// Runs `s` through `a` one sample at a time and through `b` with PushMany in chunks of
// `chunk` samples, comparing every output.
void Compare(StreamingEstimator& a, StreamingEstimator& b, const Samples& s, std::size_t chunk) {
  const std::size_t count = s.t.size();
  const int m = a.config().order;
  const std::size_t stride = static_cast<std::size_t>(m) + 1;
  std::vector<double> d(count * stride), t_eval(count);
  std::vector<Refusal> refusal(count);
  std::vector<EstimateStatus> status(count);
  PushManyOutput out{.d = d.data(), .stride = stride, .first = 0, .last = m,
                     .t_eval = t_eval.data(), .refusal = refusal.data(), .status = status.data()};
  for (std::size_t from = 0; from < count; from += chunk) {
    const std::size_t n = std::min(chunk, count - from);
    PushManyOutput o = out;
    o.d += from * stride;
    o.t_eval += from;
    o.refusal += from;
    o.status += from;
    b.PushMany(std::span(s.t).subspan(from, n), std::span(s.y).subspan(from, n), o);
  }
  for (std::size_t i = 0; i < count; ++i) {
    const Refusal r = a.Push(s.t[i], s.y[i]);
    const Estimate& e = a.Current();
    CheckEstimate(e, a.config(), i);
    const std::string at = " at sample " + std::to_string(i);
    if (r != refusal[i]) Fail("PushMany refusal differs from Push" + at);
    if (e.status != status[i]) Fail("PushMany status differs from Current" + at);
    const bool valid = r == Refusal::kNone && e.ready();
    if (!SameBits(valid ? e.t_s : kNaN, t_eval[i])) Fail("PushMany t_eval differs" + at);
    for (int k = 0; k <= m; ++k) {
      if (!SameBits(valid ? e.d[k] : kNaN, d[i * stride + k]))
        Fail("PushMany d[" + std::to_string(k) + "] differs from Current" + at);
    }
  }
  CheckEstimate(b.Current(), b.config(), count);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider p(data, size);
  const StreamConfig first = ConsumeConfig(p);
  const StreamConfig second = ConsumeConfig(p);
  const std::size_t chunk = p.ConsumeIntegralInRange<std::size_t>(1, 600);
  const std::size_t split = p.ConsumeIntegralInRange<std::size_t>(0, 2000);
  const double t0 = p.ConsumeBool() ? 0.0 : p.ConsumeFloatingPointInRange(-1e6, 1e7);
  try {
    first.Validate();
  } catch (const std::exception&) {
    return 0;
  }
  StreamingEstimator a(first), b(first);
  Samples s = ConsumeSamples(p, first.ts_s, t0, 2000);
  Samples head, tail;
  const std::size_t cut = std::min(split, s.t.size());
  head.t.assign(s.t.begin(), s.t.begin() + cut);
  head.y.assign(s.y.begin(), s.y.begin() + cut);
  tail.t.assign(s.t.begin() + cut, s.t.end());
  tail.y.assign(s.y.begin() + cut, s.y.end());
  Compare(a, b, head, chunk);
  bool reconfigured = false;
  try {
    second.Validate();
    reconfigured = true;
  } catch (const std::exception&) {
  }
  if (reconfigured) {
    a.Reconfigure(second);
    b.Reconfigure(second);
  }
  Compare(a, b, tail, chunk);
  for (const StreamingEstimator* e : {&a, &b}) {
    const StreamCounters& c = e->counters();
    if (c.accepted + c.rejected() != s.t.size()) Fail("counters do not add up to the pushes");
  }
  if (a.counters().accepted != b.counters().accepted) Fail("PushMany accepted another count");
  return 0;
}

// derivlab_bench: ns per sample of the estimator paths, for n+1 ∈ {51, 251, 1001} samples per
// window and order M ∈ {1, 2, 3}. Names are BM_<path>/<n+1>/<M>:
//   BM_Stream      StreamingEstimator::Update (push one sample, get derivatives 0..M)
//   BM_Batch       EstimateBatch over a recorded uniform signal (causal), per sample
//   BM_FilterUniform FilterUniform (the j = 1 FIR over a uniform signal, Eigen dot), per sample
//   BM_DirectFir   the baseline: a plain loop h·y over the window for every sample (j = 1); also at
//                  n+1 = 11, 21, 31 (the short windows of BM_Uniform)
//   BM_Uniform/<n+1>/<M>/<method>  UniformFilter (uniform_filter.h) over a uniform signal, j = 1,
//                  per sample: method 0 its own choice (ChooseFirMethod), 1 direct, 2 moments
//   BM_Variants64/<path>  64 least-squares variants on one channel (n+1 = 51, M = 1..3, j = 1,
//                  end or centre), per variant and sample: path 0 64 independent
//                  Differentiators (Push + Current), 1 one SharedWindow, 2 VariantBank::Feed
//                  (shared, with its outputs and history) appending to a vector, 3 the same
//                  reading the bank's own output records (Feed(t, value_of))
//   BM_Family/<f>  Differentiator::Push + Current of each family (differentiator.h), j = 1, at a
//                  setting of its own (f: 0 ls M=2 n=50, 1 jacobi α=1 β=0 M=2 n=50, 2 kalman
//                  r=3, 3 levant n_L=2, 4 butterworth order 2 at 20 Hz)
// Run: derivlab_bench --benchmark_min_time=0.5 ; the per_sample counter (CPU time per sample)
// is the figure.
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/differentiator.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/estimator/uniform_filter.h"
#include "derivlab/estimator/shared_window.h"
#include "derivlab/estimator/variant_bank.h"

namespace {

constexpr double kTs = 1e-3;
constexpr std::size_t kSignal = 1 << 16;

// A noisy, offset signal: what a sensor would deliver.
const std::vector<double>& Signal() {
  static const std::vector<double> y = [] {
    std::vector<double> v(kSignal);
    std::mt19937_64 rng(1);
    std::normal_distribution<double> noise(0.0, 0.01);
    for (std::size_t k = 0; k < kSignal; ++k) {
      const double t = k * kTs;
      v[k] = 10.0 + std::sin(2 * std::numbers::pi * 1.3 * t) + noise(rng);
    }
    return v;
  }();
  return y;
}

void PerSample(benchmark::State& state, std::int64_t samples) {
  state.SetItemsProcessed(samples);
  // CPU seconds per sample, printed with an SI prefix ("13.8ns").
  state.counters["per_sample"] = benchmark::Counter(
      static_cast<double>(samples), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Stream(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  derivlab::estimator::StreamConfig cfg;
  cfg.order = static_cast<int>(state.range(1));
  cfg.n = window - 1;
  cfg.ts_s = kTs;
  derivlab::estimator::StreamingEstimator stream(cfg);
  const auto& y = Signal();
  std::int64_t k = 0;
  for (; k < window; ++k) stream.Update(k * kTs, y[k]);  // fill the window first
  std::int64_t samples = 0;
  for (auto _ : state) {
    const derivlab::estimator::Estimate& e = stream.Update(static_cast<double>(k) * kTs, y[k & (kSignal - 1)]);
    benchmark::DoNotOptimize(e.d[1]);
    ++k;
    ++samples;
  }
  if (!stream.Current().ready() || stream.counters().degraded_estimates != 0) {
    state.SkipWithError("stream was not ready or degraded");
  }
  PerSample(state, samples);
}

void BM_Batch(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  derivlab::estimator::StreamConfig cfg;
  cfg.order = static_cast<int>(state.range(1));
  cfg.n = window - 1;
  cfg.ts_s = kTs;
  const auto& y = Signal();
  std::vector<double> t(kSignal);
  for (std::size_t k = 0; k < kSignal; ++k) t[k] = k * kTs;
  std::int64_t samples = 0;
  for (auto _ : state) {
    const auto r = derivlab::estimator::EstimateBatch(t, y, cfg, 1, derivlab::estimator::BatchMode::kCausal);
    benchmark::DoNotOptimize(r.value.back());
    samples += static_cast<std::int64_t>(kSignal);
  }
  PerSample(state, samples);
}

void BM_FilterUniform(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  const derivlab::estimator::Design design({1, static_cast<int>(state.range(1)), window - 1, kTs});
  const auto& y = Signal();
  std::int64_t samples = 0;
  for (auto _ : state) {
    const auto out = derivlab::estimator::FilterUniform(design, y);
    benchmark::DoNotOptimize(out.back());
    samples += static_cast<std::int64_t>(kSignal - window + 1);
  }
  PerSample(state, samples);
}

void BM_DirectFir(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  const derivlab::estimator::Design design({1, static_cast<int>(state.range(1)), window - 1, kTs});
  const std::vector<double>& h = design.weights();
  const auto& y = Signal();
  std::size_t k = window;
  std::int64_t samples = 0;
  for (auto _ : state) {
    if (k >= kSignal) k = window;
    const double* w = y.data() + k - window;
    double s = 0.0;
    for (int i = 0; i < window; ++i) s += h[i] * w[i];
    benchmark::DoNotOptimize(s);
    ++k;
    ++samples;
  }
  PerSample(state, samples);
}

void BM_Uniform(benchmark::State& state) {
  using derivlab::estimator::FirMethod;
  const int window = static_cast<int>(state.range(0));
  const derivlab::estimator::Design design({1, static_cast<int>(state.range(1)), window - 1, kTs});
  const std::optional<FirMethod> method =
      state.range(2) == 0 ? std::nullopt : std::optional(static_cast<FirMethod>(state.range(2) - 1));
  const derivlab::estimator::UniformFilter filter(design, method);
  state.SetLabel(derivlab::estimator::ToString(filter.method()));
  const auto& y = Signal();
  std::vector<double> out(y.size());
  std::int64_t samples = 0;
  for (auto _ : state) {
    filter.Apply(y, out);
    benchmark::DoNotOptimize(out.back());
    samples += static_cast<std::int64_t>(kSignal - window + 1);
  }
  PerSample(state, samples);
}

void UniformSizes(benchmark::internal::Benchmark* b) {
  for (int window : {11, 21, 31, 51, 251, 1001}) {
    for (int order : {1, 2, 3}) {
      for (int method : {0, 1, 2}) b->Args({window, order, method});
    }
  }
}

void BM_Variants64(benchmark::State& state) {
  namespace est = derivlab::estimator;
  constexpr int kVariants = 64;
  const auto& y = Signal();
  std::vector<est::VariantSpec> specs;
  for (int v = 0; v < kVariants; ++v) {
    est::VariantSpec s;
    s.id = "v" + std::to_string(100 + v);
    s.channel = "x";
    s.order = 1 + v % 3;
    s.window_s = 50 * kTs;
    s.at = v % 2 ? est::EvalPoint::Center() : est::EvalPoint::End();
    specs.push_back(s);
  }
  std::vector<std::unique_ptr<est::Differentiator>> alone;
  std::optional<est::SharedWindow> shared;
  est::VariantBank bank(kTs, 0.01, 0.0);
  std::vector<est::VariantOutput> out;
  out.reserve(kVariants);
  for (const auto& s : specs) {
    if (state.range(0) == 0) alone.push_back(est::MakeDifferentiator(s.ToDifferentiatorSpec(kTs)));
    if (state.range(0) == 1) {
      if (!shared) shared.emplace(50, kTs);
      shared->Add(s.order, s.at);
    }
    if (state.range(0) >= 2) bank.Add(s);
  }
  std::int64_t k = 0;
  double sink = 0.0;
  auto step = [&] {
    const double t = static_cast<double>(k) * kTs;
    const double v = y[k & (kSignal - 1)];
    if (state.range(0) == 0) {
      for (auto& d : alone) {
        d->Push(t, v);
        sink += d->Current().d[1];
      }
    } else if (state.range(0) == 1) {
      shared->Push(t, v);
      for (int m = 0; m < kVariants; ++m) sink += shared->Current(m).d[1];
    } else if (state.range(0) == 2) {
      out.clear();
      bank.Feed(t, [&](const std::string&) { return std::optional<double>(v); }, out);
      for (const auto& o : out) sink += o.estimate.d[1];
    } else {
      for (const auto& o : bank.Feed(t, [&](const std::string&) { return std::optional<double>(v); }))
        sink += o.estimate.d[1];
    }
    ++k;
  };
  for (; k < 200;) step();  // past the start-up
  std::int64_t samples = 0;
  for (auto _ : state) {
    step();
    samples += kVariants;
  }
  benchmark::DoNotOptimize(sink);
  PerSample(state, samples);
}

void BM_Family(benchmark::State& state) {
  using derivlab::estimator::Family;
  derivlab::estimator::DifferentiatorSpec spec;
  spec.family = static_cast<Family>(state.range(0));
  spec.deriv = 1;
  spec.ts_s = kTs;
  spec.order = 2;
  spec.n = 50;
  spec.alpha = 1.0;
  spec.chain_order = 3;
  spec.q = 1e3;
  spec.r_var = 1e-4;
  spec.levant_order = 2;
  spec.lipschitz = 100.0;
  spec.filter_order = 2;
  spec.cutoff_hz = 20.0;
  const auto d = derivlab::estimator::MakeDifferentiator(spec);
  state.SetLabel(derivlab::estimator::ToString(spec.family));
  const auto& y = Signal();
  std::int64_t k = 0;
  for (; k < 2000; ++k) d->Push(k * kTs, y[k]);  // past every family's start-up
  std::int64_t samples = 0;
  for (auto _ : state) {
    d->Push(static_cast<double>(k) * kTs, y[k & (kSignal - 1)]);
    benchmark::DoNotOptimize(d->Current().d[1]);
    ++k;
    ++samples;
  }
  if (!d->Current().ready()) state.SkipWithError("not ready");
  PerSample(state, samples);
}

void Sizes(benchmark::internal::Benchmark* b) {
  for (int window : {51, 251, 1001}) {
    for (int order : {1, 2, 3}) b->Args({window, order});
  }
}

// BM_DirectFir also at the short windows of BM_Uniform, to compare every window in one run.
void FirSizes(benchmark::internal::Benchmark* b) {
  for (int window : {11, 21, 31, 51, 251, 1001}) {
    for (int order : {1, 2, 3}) b->Args({window, order});
  }
}

}  // namespace

BENCHMARK(BM_Stream)->Apply(Sizes);
BENCHMARK(BM_Batch)->Apply(Sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FilterUniform)->Apply(Sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DirectFir)->Apply(FirSizes);
BENCHMARK(BM_Uniform)->Apply(UniformSizes);
BENCHMARK(BM_Variants64)->DenseRange(0, 3);
BENCHMARK(BM_Family)->DenseRange(0, 4);

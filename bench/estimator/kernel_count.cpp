// derivlab_kernel_count <path> <n+1> <M> <samples>: runs one estimator path over <samples>
// samples of a noisy uniform signal (j = 1), for bench/estimator/callgrind.sh, which counts the
// instructions of two runs and divides the difference by the difference in samples. Paths:
//   stream          StreamingEstimator::Update per sample (BM_Stream)
//   direct_loop     the plain loop h·y per sample (BM_DirectFir)
//   filter_direct   UniformFilter, FirMethod::kDirect (BM_Uniform/.../1)
//   filter_moments  UniformFilter, FirMethod::kMoments (BM_Uniform/.../2)
//   alone64         64 Differentiators of the window, Push + Current (per sample of all 64)
//   shared64        one SharedWindow of the same 64 designs
//   bank64          VariantBank::Feed of the same 64 variants (shared), its outputs appended to
//                   a vector (Feed(t, value_of, out))
//   bank64_span     the same, the outputs read in the bank's own records (Feed(t, value_of))
//   none            only the signal (subtracted from the others by callgrind.sh)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "derivlab/estimator/differentiator.h"
#include "derivlab/estimator/shared_window.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/estimator/uniform_filter.h"
#include "derivlab/estimator/variant_bank.h"

namespace est = derivlab::estimator;

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s <path> <n+1> <M> <samples>\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];
  const int taps = std::atoi(argv[2]);
  const int order = std::atoi(argv[3]);
  const long samples = std::atol(argv[4]);
  constexpr double kTs = 1e-3;
  if (taps < 2 || order < 1 || order >= taps || samples < taps) {
    std::fprintf(stderr, "bad arguments: n+1 %d, M %d, samples %ld\n", taps, order, samples);
    return 2;
  }
  std::vector<double> y(static_cast<std::size_t>(samples));
  unsigned state = 1;
  for (long k = 0; k < samples; ++k) {
    state = state * 1664525u + 1013904223u;
    y[k] = 10.0 + std::sin(0.008 * k) + 1e-2 * (state >> 8) / 16777216.0;
  }
  const est::Design design({1, order, taps - 1, kTs});
  double sink = 0.0;
  if (path == "none") {
    sink = y.back();
  } else if (path == "stream") {
    est::StreamConfig c;
    c.order = order;
    c.n = taps - 1;
    c.ts_s = kTs;
    est::StreamingEstimator s(c);
    for (long k = 0; k < samples; ++k) sink += s.Update(k * kTs, y[k]).d[1];
  } else if (path == "direct_loop") {
    const std::vector<double>& h = design.weights();
    for (long k = taps; k <= samples; ++k) {
      const double* w = y.data() + k - taps;
      double s = 0.0;
      for (int i = 0; i < taps; ++i) s += h[i] * w[i];
      sink += s;
    }
  } else if (path == "filter_direct" || path == "filter_moments") {
    const est::UniformFilter f(design, path == "filter_direct" ? est::FirMethod::kDirect
                                                               : est::FirMethod::kMoments);
    const std::vector<double> out = f.Apply(y);
    sink += out.back();
  } else if (path == "alone64" || path == "shared64") {
    std::vector<std::unique_ptr<est::Differentiator>> alone;
    est::SharedWindow shared(taps - 1, kTs);
    for (int v = 0; v < 64; ++v) {
      est::DifferentiatorSpec d;
      d.order = 1 + v % order;
      d.n = taps - 1;
      d.ts_s = kTs;
      d.at = v % 2 ? est::EvalPoint::Center() : est::EvalPoint::End();
      if (path == "alone64") alone.push_back(est::MakeDifferentiator(d));
      else shared.Add(d.order, d.at);
    }
    for (long k = 0; k < samples; ++k) {
      if (path == "alone64") {
        for (auto& d : alone) {
          d->Push(k * kTs, y[k]);
          sink += d->Current().d[1];
        }
      } else {
        shared.Push(k * kTs, y[k]);
        for (int v = 0; v < 64; ++v) sink += shared.Current(v).d[1];
      }
    }
  } else if (path == "bank64" || path == "bank64_span") {
    est::VariantBank bank(kTs, 0.01, 0.0);
    for (int v = 0; v < 64; ++v) {
      est::VariantSpec s;
      s.id = "v" + std::to_string(100 + v);
      s.channel = "x";
      s.order = 1 + v % order;
      s.window_s = (taps - 1) * kTs;
      s.at = v % 2 ? est::EvalPoint::Center() : est::EvalPoint::End();
      bank.Add(s);
    }
    std::vector<est::VariantOutput> out;
    out.reserve(64);
    const bool span = path == "bank64_span";
    for (long k = 0; k < samples; ++k) {
      const double value = y[k];
      auto value_of = [&](const std::string&) { return std::optional<double>(value); };
      if (span) {
        for (const auto& o : bank.Feed(k * kTs, value_of)) sink += o.estimate.d[1];
      } else {
        out.clear();
        bank.Feed(k * kTs, value_of, out);
        for (const auto& o : out) sink += o.estimate.d[1];
      }
    }
  } else {
    std::fprintf(stderr, "unknown path %s\n", path.c_str());
    return 2;
  }
  std::printf("%.17g\n", sink);
  return 0;
}

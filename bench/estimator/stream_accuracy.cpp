// derivlab_stream_accuracy: the streaming estimator's recursive (running-moment) update against
// the direct FIR h·y on the same window, over a long run (default 10^8 samples).
//
// Error measure, for every checked sample and derivative j = 0..M:
//
//     rel = |stream_j − fir_j| / Σ_i |h_i·y_i|
//
// Σ|h_i·y_i| is the condition scale of the FIR's own dot product: rounding in h·y is bounded by
// about (n+1)·ε·Σ|h_i·y_i|, so `rel` says how far the stream is from the FIR in units the FIR
// itself can resolve, independent of whether the derivative happens to cross zero. (|fir| alone
// is no scale: the derivative of a sine passes through zero.)
//
// All windows and orders see one signal: y = 100 + sin(2π·1.3t) + 0.5·sin(2π·7.7t) + N(0, 0.01²)
// sampled at t = k·Ts, Ts = 1 ms, so the run spans 10^5 s for 10^8 samples and the offset of 100
// tests cancellation. The stream runs on every sample; the FIR is checked every --check-every
// samples (a prime, so checks fall at every phase of the resynchronisation cycle) and on every
// one of the last --tail samples. Exit status 1 when the worst error exceeds --limit.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/streaming.h"

namespace {

struct Case {
  int window = 0;  // n + 1
  int order = 0;
  std::unique_ptr<derivlab::estimator::StreamingEstimator> stream;
  std::vector<derivlab::estimator::Design> designs;  // j = 0..M
  std::vector<double> max_rel;            // per j
  std::vector<double> max_abs;            // per j
  std::int64_t checks = 0;
  std::int64_t not_uniform = 0;           // estimates that were not kReady (should be 0)
};

std::vector<int> ParseList(const std::string& text) {
  std::vector<int> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stoi(item));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Streaming estimator vs direct FIR: max relative error over a long run"};
  double samples_d = 1e8;
  int check_every = 997;
  int tail = 5000;
  int resync = 0;
  double limit = 1e-9;
  std::string windows = "51,251,1001";
  std::string orders = "1,2,3";
  app.add_option("--samples", samples_d, "samples to stream (default 1e8)")->capture_default_str();
  app.add_option("--check-every", check_every, "compare with the FIR every K samples (prime)")
      ->capture_default_str();
  app.add_option("--tail", tail, "also compare every one of the last N samples")
      ->capture_default_str();
  app.add_option("--windows", windows, "window sizes n+1")->capture_default_str();
  app.add_option("--orders", orders, "orders M")->capture_default_str();
  app.add_option("--resync", resync, "StreamConfig::resync_interval (0: one window)")
      ->capture_default_str();
  app.add_option("--limit", limit, "fail (exit 1) above this relative error")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const auto total = static_cast<std::int64_t>(samples_d);
  if (total < 2000 || check_every < 1 || tail < 0) {
    std::fprintf(stderr, "error: --samples must be >= 2000, --check-every >= 1, --tail >= 0\n");
    return 2;
  }

  constexpr double kTs = 1e-3;
  std::vector<Case> cases;
  int max_window = 0;
  try {
    for (int w : ParseList(windows)) {
      for (int m : ParseList(orders)) {
        Case c;
        c.window = w;
        c.order = m;
        derivlab::estimator::StreamConfig cfg;
        cfg.order = m;
        cfg.n = w - 1;
        cfg.ts_s = kTs;
        cfg.resync_interval = resync;
        c.stream = std::make_unique<derivlab::estimator::StreamingEstimator>(cfg);
        for (int j = 0; j <= m; ++j) c.designs.emplace_back(cfg.AsDesign(j));
        c.max_rel.assign(m + 1, 0.0);
        c.max_abs.assign(m + 1, 0.0);
        cases.push_back(std::move(c));
        max_window = std::max(max_window, w);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }

  // History of the signal for the FIR: a power-of-two ring, copied out oldest first on checks.
  std::size_t ring_size = 1;
  while (ring_size < static_cast<std::size_t>(max_window)) ring_size <<= 1;
  std::vector<double> ring(ring_size), window(max_window);
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> noise(0.0, 0.01);
  const double w1 = 2 * std::numbers::pi * 1.3, w2 = 2 * std::numbers::pi * 7.7;

  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t k = 0; k < total; ++k) {
    const double t = static_cast<double>(k) * kTs;
    const double y = 100.0 + std::sin(w1 * t) + 0.5 * std::sin(w2 * t) + noise(rng);
    ring[k & (ring_size - 1)] = y;
    const bool check = (k % check_every == 0) || k >= total - tail;
    for (Case& c : cases) {
      const derivlab::estimator::Estimate& e = c.stream->Update(t, y);
      if (k + 1 < c.window || !check) continue;
      if (e.status != derivlab::estimator::EstimateStatus::kReady) {
        ++c.not_uniform;
        continue;
      }
      for (int i = 0; i < c.window; ++i) window[i] = ring[(k - c.window + 1 + i) & (ring_size - 1)];
      const std::span<const double> win(window.data(), c.window);
      for (int j = 0; j <= c.order; ++j) {
        const derivlab::estimator::Design& d = c.designs[j];
        const double fir = d.Apply(win);
        double scale = 0.0;
        const auto& h = d.weights();
        for (int i = 0; i < c.window; ++i) scale += std::abs(h[i] * win[i]);
        const double err = std::abs(e.d[j] - fir);
        c.max_abs[j] = std::max(c.max_abs[j], err);
        c.max_rel[j] = std::max(c.max_rel[j], err / scale);
      }
      ++c.checks;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::printf("streaming vs direct FIR over %lld samples (t up to %.0f s), %.1f s wall\n",
              static_cast<long long>(total), static_cast<double>(total) * kTs, seconds);
  std::printf("rel = |stream - fir| / sum_i |h_i y_i|; checked every %d samples and the last %d\n",
              check_every, tail);
  std::printf("%6s %3s %10s %6s  %-34s  %s\n", "n+1", "M", "checks", "!ready",
              "max rel error, j = 0..M", "max abs error, j = 0..M");
  double worst = 0.0;
  bool all_ready = true;
  for (const Case& c : cases) {
    std::string rel, abs;
    char buf[32];
    for (int j = 0; j <= c.order; ++j) {
      std::snprintf(buf, sizeof buf, "%s%.2e", j ? " " : "", c.max_rel[j]);
      rel += buf;
      std::snprintf(buf, sizeof buf, "%s%.2e", j ? " " : "", c.max_abs[j]);
      abs += buf;
      worst = std::max(worst, c.max_rel[j]);
    }
    std::printf("%6d %3d %10lld %6lld  %-34s  %s\n", c.window, c.order,
                static_cast<long long>(c.checks), static_cast<long long>(c.not_uniform),
                rel.c_str(), abs.c_str());
    all_ready = all_ready && c.not_uniform == 0 && c.checks > 0;
  }
  std::printf("worst relative error %.3e (limit %.1e): %s\n", worst, limit,
              worst <= limit && all_ready ? "PASS" : "FAIL");
  return worst <= limit && all_ready ? 0 : 1;
}

// derivlab/monitor/monitor.h over a long run: the monitor runs for hours at 1 kHz with many
// variants, so everything it keeps per variant and per channel must be bounded (rings trimmed
// by time, a fixed latency reservoir, no aligned record with record_s = 0). Fed as the soak
// benchmark's monitor is (8 variants, delay window 1 s, a summary every 5 s), glibc's count of
// allocated bytes must not grow from the first to the second half of the run.
#include <malloc.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "derivlab/monitor/monitor.h"
#include "synthetic.h"

namespace derivlab::monitor {
namespace {
using testing::NoisyTone;
using testing::ToneEstimator;
using testing::ToneTruth;

constexpr double kTs = 1e-3;

std::size_t AllocatedBytes() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

TEST(MonitorMemory, StaysFlatOverALongRunWithEightVariants) {
  MonitorConfig config;
  config.tracker.delay_window_s = 1.0;
  config.tracker.record_s = 0.0;
  config.tracker.latency_max_exact = 16384;
  std::vector<ToneEstimator> variants;
  std::vector<std::string> ids;
  for (int deriv = 1; deriv <= 2; ++deriv) {
    for (int order = deriv; order <= deriv + 1; ++order) {
      for (int n : {50, 100}) {
        variants.push_back(ToneEstimator{deriv, order, n, kTs, 0.01});
        ids.push_back("v" + std::to_string(ids.size()));
      }
    }
  }
  // Three stretches of 40 s: the first fills every ring, reservoir and window; the other two
  // must end with the same allocated bytes.
  constexpr std::uint64_t kStretch = 40000;
  const auto y = NoisyTone(3 * kStretch, kTs, 0.01, 7);
  Monitor m(config);
  std::vector<std::size_t> allocated;
  std::uint64_t seq = 0;
  for (int stretch = 0; stretch < 3; ++stretch) {
    for (std::uint64_t k = 0; k < kStretch; ++k, ++seq) {
      m.OnTruth("x1", ToneTruth(seq, kTs));
      for (std::size_t v = 0; v < variants.size(); ++v) m.OnEstimate(ids[v], "x1", variants[v].At(y, seq));
      if (seq % 5000 == 0) {
        ASSERT_EQ(m.Summaries().size(), variants.size());
      }
    }
    allocated.push_back(AllocatedBytes());
  }
  const auto s = m.Summaries();
  ASSERT_EQ(s.size(), variants.size());
  for (const auto& v : s) EXPECT_EQ(v.received, 3 * kStretch) << v.id;
  // Deque nodes and vectors come and go; what remains allocated must not creep. The slack is
  // far below what one kept sample per estimate would add (8 variants x 40 000 x 8 bytes).
  constexpr std::size_t kSlack = 16 * 1024;
  std::printf("allocated bytes after 40 s %zu, 80 s %zu, 120 s %zu\n", allocated[0], allocated[1], allocated[2]);
  EXPECT_LE(allocated[2], allocated[1] + kSlack);
}

}  // namespace
}  // namespace derivlab::monitor

// A large recording for the replay benchmark (bench/lab/replay.sh; a benchmark tool, never a
// test): `samples` measurements and ground-truth samples of one plant "chen" at Ts = 1 ms, one
// channel "x1", stored as derivlab-recorder stores them (XCDR1 of idl/dds/lab_types.idl, zstd
// chunks of 1 MiB, publish time = log time = the sample's time from now on).
//   derivlab_replay_bench_file OUT.mcap SAMPLES
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/writer.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT.mcap SAMPLES\n", argv[0]);
    return 2;
  }
  const long samples = std::strtol(argv[2], nullptr, 10);
  if (samples <= 0) {
    std::fprintf(stderr, "error: SAMPLES %s is not a positive count\n", argv[2]);
    return 2;
  }
  using derivlab::mcap::cdr::Writer;
  derivlab::mcap::Writer w(argv[1]);
  const auto ms = w.AddSchema("derivlab::msg::Measurement", "omgidl", "");
  const auto gs = w.AddSchema("derivlab::msg::GroundTruth", "omgidl", "");
  const auto mc = w.AddChannel(ms, "derivlab/measurement", "cdr");
  const auto gc = w.AddChannel(gs, "derivlab/ground_truth", "cdr");
  const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
  for (long k = 0; k < samples; ++k) {
    const double t = k * 1e-3;
    const auto pub = t0 + static_cast<std::uint64_t>(k) * 1'000'000ULL;
    Writer m;  // Measurement: source, seq, t_s, ts_s, pub_time_ns, count, channels[8]
    m.WriteString("chen");
    m.Write<std::uint64_t>(k);
    m.Write<double>(t);
    m.Write<double>(1e-3);
    m.Write<std::int64_t>(static_cast<std::int64_t>(pub));
    m.Write<std::uint8_t>(1);
    for (int i = 0; i < 8; ++i) {
      m.WriteString(i == 0 ? "x1" : "");
      m.Write<double>(i == 0 ? std::sin(t) + 0.01 * std::cos(977.0 * t) : 0.0);
    }
    w.WriteMessage(mc, static_cast<std::uint32_t>(k), pub, pub, m.bytes().data(), m.bytes().size());
    Writer g;  // GroundTruth: source, seq, t_s, pub_time_ns, count, channels[8] {name, count, d[4]}
    g.WriteString("chen");
    g.Write<std::uint64_t>(k);
    g.Write<double>(t);
    g.Write<std::int64_t>(static_cast<std::int64_t>(pub));
    g.Write<std::uint8_t>(1);
    for (int i = 0; i < 8; ++i) {
      g.WriteString(i == 0 ? "x1" : "");
      g.Write<std::uint8_t>(i == 0 ? 4 : 0);
      for (int d = 0; d < 4; ++d) g.Write<double>(i == 0 ? std::sin(t + d * M_PI / 2) : 0.0);
    }
    w.WriteMessage(gc, static_cast<std::uint32_t>(k), pub, pub, g.bytes().data(), g.bytes().size());
  }
  w.Close();
  std::printf("%s: %ld measurements and %ld ground-truth samples (%.0f s at 1 kHz)\n", argv[1],
              samples, samples, samples * 1e-3);
  return 0;
}

// MCAP writer and reader throughput for 100-byte CDR samples (a uint32 counter and 11 doubles
// of a slowly varying signal, like a plant state), 1 kHz log times, chunks closed at 1 MiB or
// 1 s. Counters: items_per_second (messages), bytes_per_message (the whole file / messages).
//   derivlab_mcap_bench --benchmark_filter=Write
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/reader.h"
#include "derivlab/mcap/writer.h"

namespace {

namespace mcap = derivlab::mcap;

constexpr std::uint64_t kT0Ns = 1'700'000'000'000'000'000ULL;
constexpr std::uint64_t kPeriodNs = 1'000'000;  // 1 kHz

std::vector<std::uint8_t> Sample(std::uint32_t i) {
  mcap::cdr::Writer w;
  w.Write(i);
  for (int k = 0; k < 11; ++k) w.Write(std::sin(1e-3 * i + k) * (k + 1));
  return w.bytes();  // 4 + 4 + 4 (padding) + 88 = 100 bytes
}

mcap::WriterOptions Options(mcap::Compression compression) {
  mcap::WriterOptions o;
  o.compression = compression;
  o.max_chunk_duration_ns = 1'000'000'000ULL;
  return o;
}

// Writes `n` samples on 4 channels (round robin) to `w`.
void WriteSamples(mcap::Writer& w, std::uint32_t n,
                  const std::vector<std::vector<std::uint8_t>>& samples) {
  const auto schema =
      w.AddSchema("bench::State", "omgidl", "struct State { uint32 seq; double x[11]; };");
  std::uint16_t ch[4];
  for (int c = 0; c < 4; ++c) ch[c] = w.AddChannel(schema, "/bench/" + std::to_string(c), "cdr");
  for (std::uint32_t i = 0; i < n; ++i) {
    const auto& s = samples[i % samples.size()];
    const std::uint64_t t = kT0Ns + i * kPeriodNs;
    w.WriteMessage(ch[i % 4], i, t, t, s.data(), s.size());
  }
}

std::vector<std::vector<std::uint8_t>> Samples() {
  std::vector<std::vector<std::uint8_t>> s;
  for (std::uint32_t i = 0; i < 4096; ++i) s.push_back(Sample(i));
  return s;
}

constexpr std::uint32_t kMessages = 200'000;

void BM_WriteToMemory(benchmark::State& state) {
  const auto samples = Samples();
  const auto compression = static_cast<mcap::Compression>(state.range(0));
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto sink = std::make_unique<mcap::MemorySink>(std::size_t{160} * kMessages);
    const mcap::MemorySink& out = *sink;
    mcap::Writer w(std::move(sink), Options(compression));
    WriteSamples(w, kMessages, samples);
    w.Close();
    bytes = out.bytes().size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kMessages);
  state.counters["bytes_per_message"] = static_cast<double>(bytes) / kMessages;
}
BENCHMARK(BM_WriteToMemory)
    ->Arg(static_cast<int>(mcap::Compression::kZstd))
    ->Arg(static_cast<int>(mcap::Compression::kNone))
    ->Unit(benchmark::kMillisecond);

void BM_WriteToFile(benchmark::State& state) {
  const auto samples = Samples();
  const auto file = std::filesystem::temp_directory_path() /
                    ("derivlab-mcap-bench-" + std::to_string(getpid()) + ".mcap");
  for (auto _ : state) {
    mcap::Writer w(file, Options(mcap::Compression::kZstd));
    WriteSamples(w, kMessages, samples);
    w.Close();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kMessages);
  state.counters["bytes_per_message"] =
      static_cast<double>(std::filesystem::file_size(file)) / kMessages;
  std::filesystem::remove(file);
}
BENCHMARK(BM_WriteToFile)->Unit(benchmark::kMillisecond);

void BM_Read(benchmark::State& state) {
  const auto samples = Samples();
  const auto compression = static_cast<mcap::Compression>(state.range(0));
  auto sink = std::make_unique<mcap::MemorySink>();
  const mcap::MemorySink& out = *sink;
  {
    mcap::Writer w(std::move(sink), Options(compression));
    WriteSamples(w, kMessages, samples);
    w.Close();
    for (auto _ : state) {
      const mcap::Recording r = mcap::ReadBytes(out.bytes().data(), out.bytes().size(), "memory");
      if (!r.ok() || r.messages.size() != kMessages) state.SkipWithError("read back wrong");
      benchmark::DoNotOptimize(r.messages.data());
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kMessages);
}
BENCHMARK(BM_Read)
    ->Arg(static_cast<int>(mcap::Compression::kZstd))
    ->Arg(static_cast<int>(mcap::Compression::kNone))
    ->Unit(benchmark::kMillisecond);

}  // namespace

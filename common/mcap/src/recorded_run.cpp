#include "derivlab/mcap/recorded_run.h"

#include <set>
#include <stdexcept>
#include <utility>

#include "derivlab/mcap/cdr.h"

namespace derivlab::mcap {
RecordedTruth DecodeGroundTruth(const std::uint8_t* data, std::size_t size) {
  cdr::Reader r(data, size);
  RecordedTruth g;
  g.source = r.ReadString();
  g.seq = r.Read<std::uint64_t>();
  g.t_s = r.Read<double>();
  g.pub_time_ns = r.Read<std::int64_t>();
  const std::size_t count_at = r.offset();
  const auto count = r.Read<std::uint8_t>();
  if (count > kMaxMeasurementChannels) {
    throw std::runtime_error("CDR: GroundTruth.count " + std::to_string(count) + " at offset " +
                             std::to_string(count_at) + " exceeds " +
                             std::to_string(kMaxMeasurementChannels));
  }
  for (int i = 0; i < kMaxMeasurementChannels; ++i) {
    RecordedTruth::Channel c;
    c.name = r.ReadString();
    const std::size_t n_at = r.offset();
    const auto n = r.Read<std::uint8_t>();
    double d[kMaxTruthValues];
    for (double& v : d) v = r.Read<double>();
    if (i >= count) continue;
    if (n > kMaxTruthValues) {
      throw std::runtime_error("CDR: TruthChannel.count " + std::to_string(n) + " at offset " +
                               std::to_string(n_at) + " exceeds " + std::to_string(kMaxTruthValues));
    }
    c.d.assign(d, d + n);
    g.channels.push_back(std::move(c));
  }
  return g;
}

RecordedRun ReadRecordedRun(const std::filesystem::path& path, const std::string& source) {
  const bool magic = HasMcapMagic(path);
  const Recording rec = ReadFile(path);  // throws ReadError when it cannot be opened
  RecordedRun out;
  out.file = rec.file;
  if (!magic) {
    const std::string what = rec.problems.empty() ? out.file + ": no MCAP magic" : rec.Describe(rec.problems.front());
    throw std::runtime_error(what + " (not an MCAP file)");
  }
  out.problems = rec.problems;
  for (const Problem& p : rec.problems) out.problem_text.push_back(rec.Describe(p));
  const auto fail = [&out](const std::string& what) {
    std::string text = out.file + ": " + what;
    for (const std::string& p : out.problem_text) text += "; the file is damaged: " + p;
    throw std::runtime_error(text);
  };
  MeasurementScan scan = ScanMeasurements(rec, source, "choose one");
  std::set<std::uint16_t> truth_ids;
  for (const auto& [id, c] : rec.channels) {
    if (c.message_encoding == "cdr" && c.topic == kGroundTruthTopic) truth_ids.insert(id);
  }
  std::vector<RecordedTruth> truth;
  std::vector<std::string> skipped = std::move(scan.skipped);
  for (const Message* m : rec.MessagesInLogTimeOrder()) {
    if (!truth_ids.count(m->channel_id)) continue;
    try {
      truth.push_back(DecodeGroundTruth(m->data.data(), m->data.size()));
    } catch (const std::runtime_error& e) {
      skipped.push_back(std::string(kGroundTruthTopic) + " message sequence " + std::to_string(m->sequence) +
                        " (log time " + std::to_string(m->log_time_ns) + " ns) skipped: " + e.what());
    }
  }
  for (const std::string& what : skipped) {
    out.problems.push_back({0, what});
    out.problem_text.push_back(out.file + ": " + what);
  }
  if (!scan.error.empty()) fail(scan.error);
  out.sources = scan.sources;
  out.source = scan.source;
  std::vector<RecordedMeasurement>& all = scan.samples;
  std::set<std::string> names;
  for (auto& s : all) {
    if (s.source != out.source) continue;
    for (const auto& [name, value] : s.channels) names.insert(name);
    out.measurements.push_back(std::move(s));
  }
  out.channels.assign(names.begin(), names.end());
  for (auto& g : truth) {
    if (g.source == out.source) out.truth.emplace(g.seq, std::move(g));
  }
  return out;
}

}  // namespace derivlab::mcap

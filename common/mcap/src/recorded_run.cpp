#include "derivlab/mcap/recorded_run.h"

#include <set>
#include <stdexcept>

#include "derivlab/mcap/cdr.h"

namespace derivlab::mcap {
namespace {

std::string Join(const std::set<std::string>& names) {
  if (names.empty()) return "none";
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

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
  const auto skipped = [&out](const Message& m, const char* topic, const std::exception& e) {
    const std::string what = std::string(topic) + " message sequence " + std::to_string(m.sequence) +
                             " (log time " + std::to_string(m.log_time_ns) + " ns) skipped: " + e.what();
    out.problems.push_back({0, what});
    out.problem_text.push_back(out.file + ": " + what);
  };

  std::set<std::uint16_t> measurement_ids, truth_ids;
  std::set<std::string> topics;
  for (const auto& [id, c] : rec.channels) {
    topics.insert(c.topic);
    if (c.message_encoding != "cdr") continue;
    if (c.topic == kMeasurementTopic) measurement_ids.insert(id);
    if (c.topic == kGroundTruthTopic) truth_ids.insert(id);
  }
  if (measurement_ids.empty())
    fail(std::string("no ") + kMeasurementTopic + " channel with cdr encoding (topics: " + Join(topics) + ")");

  std::vector<RecordedMeasurement> all;
  std::vector<RecordedTruth> truth;
  for (const Message* m : rec.MessagesInLogTimeOrder()) {
    try {
      if (measurement_ids.count(m->channel_id)) all.push_back(DecodeMeasurement(m->data.data(), m->data.size()));
      if (truth_ids.count(m->channel_id)) truth.push_back(DecodeGroundTruth(m->data.data(), m->data.size()));
    } catch (const std::runtime_error& e) {
      skipped(*m, measurement_ids.count(m->channel_id) ? kMeasurementTopic : kGroundTruthTopic, e);
    }
  }
  std::set<std::string> sources;
  for (const auto& s : all) sources.insert(s.source);
  out.sources.assign(sources.begin(), sources.end());
  if (sources.empty()) fail(std::string("no ") + kMeasurementTopic + " samples");
  if (source.empty()) {
    if (sources.size() != 1)
      fail(std::to_string(sources.size()) + " sources publish " + kMeasurementTopic +
           ": choose one (sources: " + Join(sources) + ")");
    out.source = *sources.begin();
  } else if (!sources.count(source)) {
    fail(std::string("no ") + kMeasurementTopic + " samples of source " + source + " (sources: " + Join(sources) + ")");
  } else {
    out.source = source;
  }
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

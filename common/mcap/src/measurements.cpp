#include "derivlab/mcap/measurements.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/records.h"

namespace derivlab::mcap {
namespace {

// "a, b, c" (or "none").
std::string Join(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

RecordedMeasurement DecodeMeasurement(const std::uint8_t* data, std::size_t size) {
  cdr::Reader r(data, size);
  RecordedMeasurement m;
  m.source = r.ReadString();
  m.seq = r.Read<std::uint64_t>();
  m.t_s = r.Read<double>();
  m.ts_s = r.Read<double>();
  m.pub_time_ns = r.Read<std::int64_t>();
  const std::size_t count_at = r.offset();
  const auto count = r.Read<std::uint8_t>();
  if (count > kMaxMeasurementChannels) {
    throw std::runtime_error("CDR: Measurement.count " + std::to_string(count) + " at offset " +
                             std::to_string(count_at) + " exceeds " +
                             std::to_string(kMaxMeasurementChannels));
  }
  // A fixed array: every entry is on the wire, the used ones first.
  for (int i = 0; i < kMaxMeasurementChannels; ++i) {
    std::string name = r.ReadString();
    const double value = r.Read<double>();
    if (i < count) m.channels.emplace_back(std::move(name), value);
  }
  return m;
}

bool HasMcapMagic(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char head[kMagic.size()];
  if (!in.read(head, sizeof head)) return false;
  return std::equal(kMagic.begin(), kMagic.end(), reinterpret_cast<const std::uint8_t*>(head));
}

MeasurementScan ScanMeasurements(const Recording& rec, const std::string& source,
                                 const std::string& how_to_choose) {
  MeasurementScan out;
  std::set<std::uint16_t> topic_ids;
  std::set<std::string> topics;
  for (const auto& [id, c] : rec.channels) {
    topics.insert(c.topic);
    if (c.topic == kMeasurementTopic && c.message_encoding == "cdr") topic_ids.insert(id);
  }
  if (topic_ids.empty()) {
    out.error = std::string("no ") + kMeasurementTopic + " channel with cdr encoding (topics: " +
                Join({topics.begin(), topics.end()}) + ")";
    return out;
  }
  for (const Message* m : rec.MessagesInLogTimeOrder()) {
    if (!topic_ids.count(m->channel_id)) continue;
    try {
      out.samples.push_back(DecodeMeasurement(m->data.data(), m->data.size()));
    } catch (const std::runtime_error& e) {
      out.skipped.push_back(std::string(kMeasurementTopic) + " message sequence " + std::to_string(m->sequence) +
                            " (log time " + std::to_string(m->log_time_ns) + " ns) skipped: " + e.what());
    }
  }
  std::set<std::string> sources;
  for (const auto& s : out.samples) sources.insert(s.source);
  out.sources.assign(sources.begin(), sources.end());
  if (sources.empty()) {
    out.error = std::string("no ") + kMeasurementTopic + " samples";
  } else if (source.empty() && sources.size() != 1) {
    out.error = std::to_string(sources.size()) + " sources publish " + kMeasurementTopic + ": " + how_to_choose +
                " (sources: " + Join(out.sources) + ")";
  } else if (!source.empty() && !sources.count(source)) {
    out.error = std::string("no ") + kMeasurementTopic + " samples of source " + source + " (sources: " +
                Join(out.sources) + ")";
  } else {
    out.source = source.empty() ? out.sources.front() : source;
  }
  return out;
}

RecordedSignal ReadRecordedMeasurements(const std::filesystem::path& path,
                                        const std::string& channel, const std::string& source) {
  const Recording rec = ReadFile(path);
  RecordedSignal out;
  out.file = rec.file;
  out.problems = rec.problems;
  for (const Problem& p : rec.problems) out.problem_text.push_back(rec.Describe(p));
  // A choice that cannot be made also says how the file is damaged: the damage may be why.
  const auto fail = [&out](const std::string& what) {
    std::string text = what;
    for (const std::string& p : out.problem_text) text += "; the file is damaged: " + p;
    throw std::runtime_error(text);
  };
  MeasurementScan scan = ScanMeasurements(rec, source, "pick one with --source");
  for (const std::string& what : scan.skipped) {
    out.problems.push_back({0, what});
    out.problem_text.push_back(out.file + ": " + what);
  }
  if (!scan.error.empty()) fail(out.file + ": " + scan.error);
  const std::vector<RecordedMeasurement>& samples = scan.samples;
  out.sources = scan.sources;
  out.source = scan.source;

  std::set<std::string> names;
  for (const auto& s : samples) {
    if (s.source != out.source) continue;
    for (const auto& [name, value] : s.channels) names.insert(name);
  }
  out.channels.assign(names.begin(), names.end());
  if (channel.empty()) {
    if (out.channels.size() != 1) {
      fail(out.file + ": source " + out.source + " has " +
                               std::to_string(out.channels.size()) +
                               " measurement channels: pick one with --channel (channels: " +
                               Join(out.channels) + ")");
    }
    out.channel = out.channels.front();
  } else if (!names.count(channel)) {
    fail(out.file + ": source " + out.source + " has no measurement channel " +
                             channel + " (channels: " + Join(out.channels) + ")");
  } else {
    out.channel = channel;
  }

  std::size_t number = 0;
  for (const auto& s : samples) {
    if (s.source != out.source) continue;
    ++number;
    double value = NAN;
    for (const auto& [name, v] : s.channels) {
      if (name == out.channel) {
        value = v;
        break;
      }
    }
    out.t_s.push_back(s.t_s);
    out.value.push_back(value);
    out.sample.push_back(number);
  }
  return out;
}

}  // namespace derivlab::mcap

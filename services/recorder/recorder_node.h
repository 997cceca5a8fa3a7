#pragma once
/// @file
/// derivlab-recorder's node: one reader per derivlab/* topic, with the reader side of the
/// topic's QoS preset (so transient-local topics hand a late recorder the current
/// configuration, health and events) and keep-all history; every sample is taken as the CDR
/// bytes DDS received (dds_takecdr: the 4-byte encapsulation header and the body) and written to
/// one MCAP file: one channel per topic (message encoding "cdr"), one "omgidl" schema per type
/// (lab_types.idl embedded at build time, named by the type's IDL name, e.g.
/// "derivlab::msg::Measurement"), log time = when the recorder took the sample, publish time =
/// its DDS source timestamp, a sequence per channel. A "derivlab" metadata record holds the
/// version and the config; at the end a "derivlab.counts" record the messages per topic. The open
/// chunk is written every flush period, so a killed recorder leaves all but the last
/// flush period readable.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "derivlab/mcap/writer.h"
#include "derivlab/service/service.h"
#include "recorder.pb.h"

namespace derivlab::recorder_service {

/// The recorder's validated settings.
struct RecorderSettings {
  std::string name;
  std::string out;  ///< "" = recording.mcap in the output folder
  double duration_s = 0.0;
  double health_period_s = 1.0;
  service::MetricsEndpoint metrics;  ///< GET /metrics endpoint (config field `metrics`)
  double flush_period_s = 0.5;
  bool compress = true;
  bool keep_existing = false;
  config::RecorderConfig proto;  ///< as loaded, for the metadata record
};

/// Loads and validates `file`. Throws config::ConfigError naming the file, field and value.
RecorderSettings LoadRecorderSettings(const std::filesystem::path& file);

/// `out` itself, or with `keep_existing` and a file at `out`, the first of <stem>-2<ext>,
/// <stem>-3<ext>, ... that does not exist.
std::filesystem::path RecordingPath(const std::filesystem::path& out, bool keep_existing);

/// One recorded topic: its name, the IDL name of its type and how many samples were recorded.
struct TopicCount {
  std::string topic;
  std::string type;
  std::uint64_t messages = 0;
};

class RecorderNode {
 public:
  /// Creates the readers and the file `out` (its folder too). Throws dds::DdsError or
  /// mcap::WriteError (the file cannot be created).
  RecorderNode(service::Service& svc, const RecorderSettings& settings,
               const std::filesystem::path& out);
  ~RecorderNode();
  /// Records until the duration ends or a stop is requested, then takes what is left, closes the
  /// file and logs the counts. Returns 0, or 1 after a write error (logged with the file and the
  /// reason; the recording up to the last complete chunk stays readable).
  int Run();
  /// The counts per topic so far.
  std::vector<TopicCount> counts() const;

 private:
  struct Topic;
  template <class T>
  void AddTopic(const dds::Qos& qos, const char* idl_name);
  void TakeAll(Topic& t);
  void Tick();
  void Fail(const std::string& what);

  service::Service& svc_;
  RecorderSettings settings_;
  std::filesystem::path out_;
  mcap::Writer writer_;
  std::vector<std::unique_ptr<Topic>> topics_;
  std::vector<std::uint8_t> buffer_;
  std::chrono::steady_clock::time_point last_flush_;
  bool failed_ = false;
};

}  // namespace derivlab::recorder_service

#pragma once
/// @file
/// Plays a recording back onto DDS: the samples derivlab-recorder stored (CDR bytes as DDS
/// received them, one MCAP channel per topic) are written again, byte for byte, with their
/// recorded spacing, on the writer side of each topic's QoS preset (stream topics lossless:
/// keep-all with flow control, so a slow reader pushes back instead of losing samples).
///
/// How the bytes go out: Cyclone 0.10 writes serialized samples with dds_writecdr, which takes a
/// `ddsi_serdata` of the topic's sertype; the recorded bytes become one through
/// ddsi_serdata_from_ser_iov (which checks them against the type, so a sample that does not
/// deserialize is refused, not sent). 0.10 has no call that returns a topic's sertype; a
/// serdata carries it, so Replay takes the type from one zero sample written to a reader of
/// the same topic in a partition of its own (no other reader sees it).
///
/// Timing: each sample is sent at (publish time - first publish time) / rate after the start
/// (publish time = the recorded DDS source timestamp; log time when it is missing), a sample
/// whose time has passed goes at once; rate 0 sends as fast as the readers take them.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace derivlab::replay {

/// The topics replayed when none are asked for: the plant's streams.
inline const std::vector<std::string> kDefaultTopics = {"derivlab/measurement",
                                                       "derivlab/ground_truth"};

/// A request Replay cannot carry out before it starts (a topic not in the recording, a
/// channel that is not CDR of a derivlab type): the message names the file and the topic.
class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What to replay and how.
struct ReplayOptions {
  std::filesystem::path file;
  /// Speed-up over the recorded timing: 1 = real time, N = N times faster; 0 = as fast as the
  /// readers take the samples. Must be >= 0.
  double rate = 1.0;
  /// Topics to replay (empty: kDefaultTopics; those of them not recorded are skipped).
  std::vector<std::string> topics;
  std::uint32_t domain = 0;
  /// Recorded seconds to skip: samples whose time is before the first replayed topic's first
  /// sample + start_s are not sent (to start where a reader of the recorded run started).
  /// The timing then counts from the first sample sent. Must be >= 0.
  double start_s = 0.0;
  /// Before the first sample, wait up to this long until every replayed topic has `readers`
  /// matched readers (0: do not wait). The samples written before a reader matched are lost
  /// to it (volatile topics).
  double wait_for_readers_s = 10.0;
  std::uint32_t readers = 1;
  /// After the last sample, wait up to this long until every reader acknowledged everything.
  double wait_for_acks_s = 30.0;
  /// Seconds of wall time between Progress calls (the first after one period).
  double progress_period_s = 2.0;
};

/// Where a replay is (for a progress line).
struct Progress {
  std::uint64_t messages = 0;      ///< samples written so far
  double recorded_s = 0.0;         ///< recorded time reached, from the first sample
  double recorded_span_s = 0.0;    ///< recorded time of the last sample (the whole replay)
  double wall_s = 0.0;             ///< since the first sample was written
};

/// One replayed topic.
struct TopicResult {
  std::string topic;
  std::uint64_t messages = 0;   ///< written
  std::uint64_t refused = 0;    ///< recorded bytes that are no sample of the type (not sent)
  std::uint32_t readers = 0;    ///< readers matched when the replay started
};

/// What a replay did.
struct ReplayResult {
  std::vector<TopicResult> topics;  ///< in the order replayed
  std::uint64_t messages = 0;       ///< written, all topics
  double wall_s = 0.0;              ///< from the first sample written to the last one
  double recorded_span_s = 0.0;     ///< recorded time from the first to the last sample written
  bool acknowledged = true;         ///< every reader acknowledged every sample at the end
  bool stopped = false;             ///< the stop flag ended it early
  /// Damage of the file ("<file>: offset N: what"); the complete chunks before it were
  /// replayed. Empty for a sound file.
  std::vector<std::string> problems;
  /// The first 20 samples not sent because their bytes do not deserialize ("<file>: <topic>
  /// sequence S ..."); TopicResult::refused counts them all.
  std::vector<std::string> refused;
  /// True when the file was sound and every sample was sent.
  bool ok() const { return problems.empty() && refused.empty(); }
};

/// Callbacks of a running replay (each may be empty); called on the caller's thread.
struct ReplayHooks {
  /// A line saying what the replay does (the topics and their QoS, the wait for readers).
  std::function<void(const std::string& line)> on_note;
  /// Every progress_period_s of wall time while samples are written.
  std::function<void(const Progress& progress)> on_progress;
  /// Checked between samples: true ends the replay early (SIGINT).
  std::function<bool()> stop_requested;
};

/// The topics of the recording at `path` (its channels' topic names, sorted). Throws
/// mcap::ReadError when it cannot be read.
std::vector<std::string> RecordedTopics(const std::filesystem::path& path);

/// Replays `options.file`. Throws ReplayError for an unknown topic (listing the recorded ones)
/// or a channel that cannot be replayed, std::invalid_argument for a negative rate or start,
/// mcap::ReadError when the file cannot be opened, dds::DdsError when DDS fails. Damage of the
/// file is not thrown: it is in ReplayResult::problems after every complete chunk before it
/// was replayed.
ReplayResult Replay(const ReplayOptions& options, const ReplayHooks& hooks = {});

}  // namespace derivlab::replay

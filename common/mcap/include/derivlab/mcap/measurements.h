#pragma once
/// @file
/// The measured signal of a lab recording: the `derivlab/measurement` samples that
/// derivlab-recorder stored (CDR bytes as on the wire), decoded without DDS into one channel's
/// (t_s, value) rows, for offline estimation as from a CSV file.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "derivlab/mcap/reader.h"

namespace derivlab::mcap {

/// The topic the plants publish their measurements on (one MCAP channel in a recording).
inline constexpr const char* kMeasurementTopic = "derivlab/measurement";
/// Entries of Measurement.channels (MAX_CHANNELS of idl/dds/lab_types.idl): all are serialized.
inline constexpr int kMaxMeasurementChannels = 8;

/// One measurement sample as idl/dds/lab_types.idl declares it (only the used channels).
struct RecordedMeasurement {
  std::string source;
  std::uint64_t seq = 0;
  double t_s = 0.0;
  double ts_s = 0.0;
  std::int64_t pub_time_ns = 0;
  std::vector<std::pair<std::string, double>> channels;  ///< channels[0..count)
};

/// Decodes one serialized derivlab::msg::Measurement (4-byte CDR_LE header, XCDR1 final struct:
/// source, seq, t_s, ts_s, pub_time_ns, count, then all kMaxMeasurementChannels entries of
/// {name, value}). Throws std::runtime_error naming the byte offset when the bytes run short or
/// count exceeds kMaxMeasurementChannels.
RecordedMeasurement DecodeMeasurement(const std::uint8_t* data, std::size_t size);

/// One channel of one source, in log-time order (file order for equal log times).
struct RecordedSignal {
  std::string file;     ///< the path as given, for messages
  std::string source;   ///< the plant source read
  std::string channel;  ///< the measurement channel read
  std::vector<double> t_s;    ///< Measurement.t_s of each sample
  std::vector<double> value;  ///< the channel's value; NaN where a sample lacks the channel
  /// 1-based number of each row among the source's samples (what a CSV line number is to a CSV).
  std::vector<std::size_t> sample;
  std::vector<std::string> sources;   ///< every source found, sorted
  std::vector<std::string> channels;  ///< every channel name of the source, sorted
  /// Damage of the file (the complete chunks before it were read) and undecodable samples
  /// (offset 0: a sample is named by its sequence and log time instead).
  std::vector<Problem> problems;
  /// Each problem for people: "<file>: offset N: what", or "<file>: what" for a sample.
  std::vector<std::string> problem_text;
};

/// Reads `channel` of source `source` from the `derivlab/measurement` samples of the recording
/// at `path`. An empty `source` means the only source, an empty `channel` the only channel.
/// Throws ReadError when the file cannot be opened; std::runtime_error naming the file and
/// listing what is there when there is no measurement topic, the source or channel is missing,
/// or an empty name is ambiguous (the message then also names the damage of the file, if any).
/// Damage inside the file is not thrown: the complete chunks
/// are used and the damage listed in RecordedSignal::problems.
RecordedSignal ReadRecordedMeasurements(const std::filesystem::path& path,
                                        const std::string& channel, const std::string& source);

/// The `derivlab/measurement` samples of a recording and the plant source chosen among them
/// (what ReadRecordedMeasurements and ReadRecordedRun share).
struct MeasurementScan {
  std::vector<RecordedMeasurement> samples;  ///< every source's, in log-time order
  std::vector<std::string> sources;          ///< every source found, sorted
  std::string source;                        ///< the chosen one
  /// Samples that did not decode, skipped: "derivlab/measurement message sequence N (log time
  /// T ns) skipped: why".
  std::vector<std::string> skipped;
  /// Empty when `source` is chosen; else what is wrong, without the file's name: no such
  /// channel (listing the topics), no sample, no sample of the source asked for, or several
  /// sources and no choice.
  std::string error;
};

/// Decodes the cdr `derivlab/measurement` samples of `rec` and picks `source` (empty: the only
/// one; with several, the error says `how_to_choose`, e.g. "pick one with --source").
MeasurementScan ScanMeasurements(const Recording& rec, const std::string& source,
                                 const std::string& how_to_choose);

/// True when the file at `path` starts with the MCAP magic (false if it cannot be read).
bool HasMcapMagic(const std::filesystem::path& path);

}  // namespace derivlab::mcap

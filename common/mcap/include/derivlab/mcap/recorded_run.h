#pragma once
/// @file
/// A lab recording as a whole, for playing it back: every `derivlab/measurement` sample of one
/// plant source (all its channels) and that source's `derivlab/ground_truth` samples by
/// sequence number, decoded without DDS from the CDR bytes derivlab-recorder stored.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "derivlab/mcap/measurements.h"
#include "derivlab/mcap/reader.h"

namespace derivlab::mcap {

/// The topic the plants publish their ground truth on.
inline constexpr const char* kGroundTruthTopic = "derivlab/ground_truth";
/// Entries of TruthChannel.d (MAX_TRUTH_DERIV + 1 of idl/dds/lab_types.idl).
inline constexpr int kMaxTruthValues = 4;

/// One ground-truth sample as idl/dds/lab_types.idl declares it (only the used channels).
struct RecordedTruth {
  struct Channel {
    std::string name;
    std::vector<double> d;  ///< d[0..count): the value and its derivatives
  };
  std::string source;
  std::uint64_t seq = 0;
  double t_s = 0.0;
  std::int64_t pub_time_ns = 0;
  std::vector<Channel> channels;  ///< channels[0..count)
};

/// Decodes one serialized derivlab::msg::GroundTruth (CDR_LE, XCDR1 final struct: source, seq,
/// t_s, pub_time_ns, count, then all kMaxMeasurementChannels entries of {name, count,
/// d[kMaxTruthValues]}). Throws std::runtime_error naming the byte offset when the bytes run
/// short, or a count is out of range.
RecordedTruth DecodeGroundTruth(const std::uint8_t* data, std::size_t size);

/// One source of a recording.
struct RecordedRun {
  std::string file;                       ///< the path as given, for messages
  std::string source;                     ///< the plant source read
  std::vector<std::string> sources;       ///< every source of derivlab/measurement, sorted
  std::vector<std::string> channels;      ///< every measurement channel of the source, sorted
  std::vector<RecordedMeasurement> measurements;  ///< the source's samples in log-time order
  std::map<std::uint64_t, RecordedTruth> truth;   ///< the source's ground truth by seq (first kept)
  /// Damage of the file (the complete chunks before it were read) and undecodable samples.
  std::vector<Problem> problems;
  /// Each problem for people: "<file>: offset N: what", or "<file>: what" for a sample.
  std::vector<std::string> problem_text;
};

/// Reads the samples of `source` (empty: the only source) from the recording at `path`.
/// Throws ReadError when the file cannot be opened; std::runtime_error naming the file when it
/// is not an MCAP file (no leading magic), has no cdr `derivlab/measurement` channel or no
/// sample on it, or the source is missing or ambiguous (with the sources there and the damage
/// of the file, if any). Damage inside the file is not thrown: every complete chunk before it
/// is used and the damage listed in RecordedRun::problems.
RecordedRun ReadRecordedRun(const std::filesystem::path& path, const std::string& source);

}  // namespace derivlab::mcap

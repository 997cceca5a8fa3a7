#pragma once
// Samples of a derivlab recording written in a test: the CDR bytes of lab types.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/recorded_run.h"

namespace derivlab::plant::testing {

// Measurement and GroundTruth as Cyclone serializes the final structs of
// idl/dds/lab_types.idl (XCDR1 LE), all fixed-array entries on the wire.
inline std::vector<std::uint8_t> EncodeMeasurement(const std::string& source, std::uint64_t seq, double t_s,
                                            const std::vector<std::pair<std::string, double>>& channels) {
  mcap::cdr::Writer w;
  w.WriteString(source);
  w.Write(seq);
  w.Write(t_s);
  w.Write(0.01);
  w.Write(static_cast<std::int64_t>(seq));
  w.Write(static_cast<std::uint8_t>(channels.size()));
  for (int i = 0; i < mcap::kMaxMeasurementChannels; ++i) {
    const bool used = i < static_cast<int>(channels.size());
    w.WriteString(used ? channels[i].first : "");
    w.Write(used ? channels[i].second : 0.0);
  }
  return w.bytes();
}

inline std::vector<std::uint8_t> EncodeGroundTruth(const std::string& source, std::uint64_t seq, double t_s,
                                            const std::vector<std::pair<std::string, std::vector<double>>>& channels) {
  mcap::cdr::Writer w;
  w.WriteString(source);
  w.Write(seq);
  w.Write(t_s);
  w.Write(static_cast<std::int64_t>(seq));
  w.Write(static_cast<std::uint8_t>(channels.size()));
  for (int i = 0; i < mcap::kMaxMeasurementChannels; ++i) {
    const bool used = i < static_cast<int>(channels.size());
    w.WriteString(used ? channels[i].first : "");
    w.Write(static_cast<std::uint8_t>(used ? channels[i].second.size() : 0));
    for (int j = 0; j < mcap::kMaxTruthValues; ++j)
      w.Write(used && j < static_cast<int>(channels[i].second.size()) ? channels[i].second[j] : 0.0);
  }
  return w.bytes();
}

}  // namespace derivlab::plant::testing

#pragma once
// The columns of a recorded log, whatever its format, for RecordedPlant.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "derivlab/analysis/csv.h"
#include "derivlab/plant/recorded_plant.h"

namespace derivlab::plant::detail {

struct LogColumns {
  analysis::CsvColumns csv;  ///< the time column, the channels and the truth columns
  std::string time_column;
  /// channel -> columns of its d1, d2, ...
  std::map<std::string, std::vector<std::string>> truth_columns;
  /// channel -> column of its true value d0 (else d0 is the recorded value)
  std::map<std::string, std::string> truth_value_columns;
  std::vector<std::string> damage;
  /// MCAP: each row's Measurement.seq (empty for a CSV: the rows are numbered 0, 1, 2, ...)
  std::vector<std::uint64_t> seq;
};

/// An MCAP recording's source `spec.source` as columns "t_s", the channels by name and, where
/// its ground truth carries a channel with derivatives, "<channel>@d0", "<channel>@d1", ...
/// Throws std::runtime_error naming the file (RecordedPlant's constructor says what).
LogColumns ReadMcapLog(const RecordedSpec& spec);

}  // namespace derivlab::plant::detail

// RecordedPlant's reading of a derivlab MCAP recording (built with derivlab::mcap).
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "derivlab/mcap/recorded_run.h"
#include "recorded_log.h"

namespace derivlab::plant {

bool IsMcapLog(const std::filesystem::path& file) {
  return file.extension() == ".mcap" || file.extension() == ".MCAP" || mcap::HasMcapMagic(file);
}

namespace detail {

LogColumns ReadMcapLog(const RecordedSpec& spec) {
  const mcap::RecordedRun run = mcap::ReadRecordedRun(spec.file, spec.source);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  LogColumns out;
  out.damage = run.problem_text;
  out.time_column = "t_s";
  analysis::CsvColumns& csv = out.csv;
  csv.source = run.file;
  const std::set<std::string> present(run.channels.begin(), run.channels.end());
  for (const std::string& c : spec.channels) {
    if (present.count(c)) continue;
    std::string list;
    for (const auto& n : run.channels) list += (list.empty() ? "" : ", ") + n;
    std::string text = run.file + ": source " + run.source + " has no measurement channel " + c + " (channels: " + list + ")";
    for (const std::string& p : run.problem_text) text += "; the file is damaged: " + p;
    throw std::runtime_error(text);
  }
  const std::size_t rows = run.measurements.size();
  csv.names.push_back(out.time_column);
  csv.values.emplace_back();
  for (const auto& m : run.measurements) csv.values.back().push_back(m.t_s);
  for (std::size_t r = 0; r < rows; ++r) csv.lines.push_back(r + 1);
  for (const auto& m : run.measurements) out.seq.push_back(m.seq);
  for (const std::string& c : spec.channels) {
    csv.names.push_back(c);
    std::vector<double>& v = csv.values.emplace_back(rows, kNaN);
    for (std::size_t r = 0; r < rows; ++r)
      for (const auto& [name, value] : run.measurements[r].channels)
        if (name == c) { v[r] = value; break; }
  }
  // Ground truth: the number of values of the channel's first truth sample (at most
  // kMaxTruthDeriv derivatives); a row without its truth sample has NaN truth.
  for (const std::string& c : spec.channels) {
    int count = 0;
    for (const auto& [seq, g] : run.truth) {
      for (const auto& ch : g.channels)
        if (ch.name == c) count = static_cast<int>(ch.d.size());
      if (count > 0) break;
    }
    count = std::min(count, kMaxTruthDeriv + 1);
    if (count < 2) continue;  // no derivative: the reference stands in
    std::vector<std::vector<double>> d(count, std::vector<double>(rows, kNaN));
    for (std::size_t r = 0; r < rows; ++r) {
      const auto it = run.truth.find(run.measurements[r].seq);
      if (it == run.truth.end()) continue;
      for (const auto& ch : it->second.channels) {
        if (ch.name != c) continue;
        for (int j = 0; j < count && j < static_cast<int>(ch.d.size()); ++j) d[j][r] = ch.d[j];
      }
    }
    for (int j = 0; j < count; ++j) {
      const std::string name = c + "@d" + std::to_string(j);
      csv.names.push_back(name);
      csv.values.push_back(std::move(d[j]));
      if (j == 0) out.truth_value_columns[c] = name;
      else out.truth_columns[c].push_back(name);
    }
  }
  return out;
}

}  // namespace detail
}  // namespace derivlab::plant

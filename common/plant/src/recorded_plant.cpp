#include "derivlab/plant/recorded_plant.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "recorded_log.h"

namespace derivlab::plant {

namespace {
constexpr int kDefaultReferenceSamples = 50;

detail::LogColumns ReadCsvLog(const RecordedSpec& spec) {
  const std::string source = spec.file.string();
  std::ifstream in(spec.file, std::ios::binary);
  if (!in) throw std::runtime_error(source + ": cannot open the recorded log");
  std::vector<std::string> names{spec.time_column};
  for (const auto& c : spec.channels) names.push_back(c);
  for (const auto& [ch, cols] : spec.truth_columns)
    for (const auto& c : cols) names.push_back(c);
  detail::LogColumns out;
  out.csv = analysis::ReadCsvColumns(in, source, names);
  out.time_column = spec.time_column;
  out.truth_columns = spec.truth_columns;
  return out;
}
}  // namespace

#ifndef DERIVLAB_HAVE_MCAP
bool IsMcapLog(const std::filesystem::path& file) {
  return file.extension() == ".mcap" || file.extension() == ".MCAP";
}

namespace detail {
LogColumns ReadMcapLog(const RecordedSpec& spec) {
  throw std::runtime_error(spec.file.string() +
                           ": an MCAP recording, and this derivlab was built without MCAP support (zstd missing)");
}
}  // namespace detail
#endif

RecordedPlant::RecordedPlant(const RecordedSpec& spec) : spec_(spec) {
  const std::string source = spec_.file.string();
  mcap_ = IsMcapLog(spec_.file);
  if (mcap_ && !std::filesystem::is_regular_file(spec_.file))
    throw std::runtime_error(source + ": cannot open the recorded log");
  detail::LogColumns log = mcap_ ? detail::ReadMcapLog(spec_) : ReadCsvLog(spec_);
  damage_ = std::move(log.damage);
  const analysis::CsvColumns& csv = log.csv;
  const std::string& time_column = log.time_column;
  const std::vector<double>& t = csv.column(time_column);

  // The usable rows: a finite time newer than the newest usable one (CheckSample on the time).
  std::vector<std::size_t> used;
  std::optional<double> newest;
  for (std::size_t r = 0; r < csv.rows(); ++r) {
    const estimator::Refusal why = estimator::CheckSample(t[r], 0.0, newest);
    if (why != estimator::Refusal::kNone) {
      bad_rows_.push_back(BadRow{csv.lines[r], why, t[r]});
      continue;
    }
    used.push_back(r);
    newest = t[r];
  }
  if (used.size() < 2)
    throw std::runtime_error(source + ": " + std::to_string(used.size()) + " usable row(s) of " +
                             (mcap_ ? "Measurement.t_s" : "column '" + time_column + "'") +
                             " (need 2 with increasing finite times)");
  // Times the lab cannot take are played from the first usable one: t - origin is exact
  // (Sterbenz) while t lies in [origin, 2 origin], so the distances between samples, and the
  // fits on them, stay the log's.
  const double first = t[used.front()], last = t[used.back()];
  origin_s_ = !mcap_ && (first < 0 || last > kMaxLabTime_s) ? first : 0.0;
  for (std::size_t r : used) t_s_.push_back(t[r] - origin_s_);
  for (std::size_t i = 0; i < used.size(); ++i) seq_.push_back(log.seq.empty() ? i : log.seq[used[i]]);
  spacing_s_ = analysis::MedianSpacing(t_s_);
  period_s_ = t_s_.back() - t_s_.front() + spacing_s_;

  reference_.order = spec_.reference_order;
  const double window_s = spec_.reference_window_s.value_or(kDefaultReferenceSamples * spacing_s_);
  if (spec_.reference_window_s) {
    const std::optional<int> n = analysis::SamplesOnSpacing(window_s, spacing_s_);
    if (!n)
      throw std::runtime_error(source + ": reference window " + std::to_string(window_s) +
                               " s is not a whole number of the log's median spacing " +
                               std::to_string(spacing_s_) + " s");
    reference_.n = *n;
  } else {
    reference_.n = kDefaultReferenceSamples;
  }
  reference_.window_s = reference_.n * spacing_s_;

  values_.resize(spec_.channels.size());
  truth_.resize(spec_.channels.size());
  for (std::size_t c = 0; c < spec_.channels.size(); ++c) {
    const std::string& name = spec_.channels[c];
    const std::vector<double>& y = csv.column(name);
    for (std::size_t r : used) values_[c].push_back(y[r]);
    std::vector<TruthValue>& truth = truth_[c];
    truth.resize(used.size());
    if (auto v = log.truth_value_columns.find(name); v != log.truth_value_columns.end()) {
      const std::vector<double>& d0 = csv.column(v->second);
      for (std::size_t i = 0; i < used.size(); ++i) truth[i].d[0] = d0[used[i]];
    } else {
      for (std::size_t i = 0; i < used.size(); ++i) truth[i].d[0] = values_[c][i];
    }
    if (auto it = log.truth_columns.find(name); it != log.truth_columns.end()) {
      const int count = static_cast<int>(it->second.size()) + 1;
      for (int j = 1; j < count; ++j) {
        const std::vector<double>& dj = csv.column(it->second[j - 1]);
        for (std::size_t i = 0; i < used.size(); ++i) truth[i].d[j] = dj[used[i]];
      }
      for (auto& v : truth) v.count = count;
      continue;
    }
    // The offline reference, d_j for j = 1..M, computed as `derivlab estimate --mode offline`.
    reference_channels_.push_back(name);
    estimator::StreamConfig config;
    config.order = reference_.order;
    config.n = reference_.n;
    config.ts_s = spacing_s_;
    const int count = reference_.order + 1;
    for (auto& v : truth) v.count = count;
    for (int j = 1; j < count; ++j) {
      const analysis::SignalEstimate e = analysis::EstimateSignal(
          analysis::SortSignalRows(csv, time_column, name),
          {.config = config, .deriv = j, .mode = estimator::BatchMode::kOffline});
      const std::vector<analysis::RowEstimate> rows = analysis::RowEstimates(e);
      for (std::size_t i = 0; i < used.size(); ++i) truth[i].d[j] = rows[used[i]].value;
    }
  }
}

std::string RecordedPlant::ReferenceText() const {
  if (reference_channels_.empty()) return {};
  char buf[80];
  std::snprintf(buf, sizeof buf, "offline estimate (M=%d, T=%g s)", reference_.order, reference_.window_s);
  std::string text = buf;
  if (reference_channels_.size() == spec_.channels.size()) return text;
  for (std::size_t i = 0; i < reference_channels_.size(); ++i) text += (i == 0 ? " of " : ", ") + reference_channels_[i];
  return text;
}

std::optional<double> RecordedPlant::SampleTime(std::uint64_t k, double /*ts_s*/) const {
  const std::uint64_t n = t_s_.size();
  const std::uint64_t pass = k / n;
  if (pass > 0 && !spec_.loop) return std::nullopt;
  return t_s_[k % n] + static_cast<double>(pass) * period_s_;
}

std::uint64_t RecordedPlant::SampleSeq(std::uint64_t k) const {
  const std::uint64_t n = t_s_.size();
  return seq_[k % n] + (k / n) * (seq_.back() - seq_.front() + 1);
}

void RecordedPlant::AdvanceTo(double t_s) {
  for (;;) {
    const std::size_t next_row = row_ + 1 == t_s_.size() ? 0 : row_ + 1;
    const std::uint64_t next_pass = next_row == 0 ? pass_ + 1 : pass_;
    if (next_pass > pass_ && !spec_.loop) return;
    const double next_t = t_s_[next_row] + static_cast<double>(next_pass) * period_s_;
    if (next_t > t_s) return;
    row_ = next_row;
    pass_ = next_pass;
  }
}

void RecordedPlant::Truth(std::span<TruthValue> out) const {
  for (std::size_t c = 0; c < truth_.size(); ++c) out[c] = truth_[c][row_];
}

bool RecordedPlant::Measure(std::span<double> out) {
  for (std::size_t c = 0; c < values_.size(); ++c) out[c] = values_[c][row_];
  return true;
}

}  // namespace derivlab::plant

#pragma once
/// @file
/// A recorded sensor log as a plant: no simulation, each usable row of the log is one sample at
/// its own timestamp (non-uniform spacing kept). The log is a CSV file, or a derivlab MCAP
/// recording (IsMcapLog): its derivlab/measurement samples of one source are the rows (time
/// Measurement.t_s, log-time order, as `derivlab estimate --input RUN.mcap` reads them) and its
/// derivlab/ground_truth samples, matched by seq, the truth of every channel they carry. Measure() gives the row's recorded
/// values; Truth() gives, per channel, the recorded value and either the log's own derivative
/// columns (truth_columns) or the offline, delay-free estimate of Section IV computed at load
/// from the whole log (the reference, which is not the truth: reference() says so).
///
/// A CSV's times are played as they are when the lab can take them, else relative to its
/// first usable row (origin_s(): epoch seconds); either way with the log's jitter, drift and
/// gaps.
///
/// Rows are sorted out as estimator::CheckSample does on their time: a row whose time is not
/// finite, equal to or older than the newest usable row's is refused (bad_rows(), with its line)
/// and never sampled. A non-finite channel value is kept: the estimator refuses it per variant,
/// as `derivlab estimate` does, so both estimate the same rows.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/estimator/refusal.h"
#include "derivlab/plant/plant_model.h"

namespace derivlab::plant {

/// The latest sample time the lab takes, seconds (msg::kMaxSampleTime_s, which the plant
/// service checks it equals; this library has no DDS types).
inline constexpr double kMaxLabTime_s = 1e7;

/// What to play back, validated by LoadRecordedLog.
struct RecordedSpec {
  std::filesystem::path file;             ///< the CSV or MCAP file (already resolved)
  std::string time_column = "t";          ///< CSV only
  std::string source;                     ///< MCAP only: the plant source; "" = the only one
  std::vector<std::string> channels;      ///< 1..8 columns
  /// channel -> columns of its d1, d2, ... (at most kMaxTruthDeriv). CSV only: an MCAP
  /// recording's truth is its ground truth.
  std::map<std::string, std::vector<std::string>> truth_columns;
  int reference_order = 1;                ///< M of the offline reference
  std::optional<double> reference_window_s;  ///< default 50 median spacings
  bool loop = false;
};

/// True when `file` is to be read as an MCAP recording: its name ends in ".mcap" or it starts
/// with the MCAP magic.
bool IsMcapLog(const std::filesystem::path& file);

/// A row left out of the playback.
struct BadRow {
  std::size_t line = 0;  ///< 1-based line in the CSV; in an MCAP recording, the sample's number
  estimator::Refusal why = estimator::Refusal::kNone;
  double t_s = 0.0;
};

/// The offline reference design actually used (n samples of the median spacing).
struct ReferenceDesign {
  int order = 1;
  int n = 50;
  double window_s = 0.0;  ///< n * spacing
};

class RecordedPlant final : public PlantModel {
 public:
  /// Reads and checks the log. Throws std::runtime_error (analysis::CsvError for the CSV's
  /// own errors: file:line, column and value) when the file cannot be read, a column is
  /// missing, a cell is not a number, fewer than 2 rows are usable, or the reference window is
  /// not a whole number of median spacings; for an MCAP recording when it is not one, has no
  /// measurement samples, the source is missing or ambiguous or a channel is missing (each
  /// naming the file). Damage inside a recording is not thrown: the complete chunks before it
  /// are played and damage() says what is wrong.
  explicit RecordedPlant(const RecordedSpec& spec);

  std::string_view kind() const override { return "recorded"; }
  std::span<const std::string> channels() const override { return spec_.channels; }
  /// Moves to the newest sample whose time is ≤ t_s.
  void AdvanceTo(double t_s) override;
  void Truth(std::span<TruthValue> out) const override;
  bool Measure(std::span<double> out) override;
  std::optional<double> SampleTime(std::uint64_t k, double ts_s) const override;

  /// The sequence number sample k is published with (Measurement.seq, GroundTruth.seq): k for
  /// a CSV; for an MCAP recording the recorded sample's own seq (its gaps kept), so that
  /// t_s = seq * Ts holds as it did in the recorded run (a recorder that joined late, or lost
  /// a chunk, does not shift the times against the numbers). A loop's pass p adds p times the
  /// seq span of one pass.
  std::uint64_t SampleSeq(std::uint64_t k) const;
  /// Median spacing of the usable rows' times, seconds (the nominal Ts).
  double spacing_s() const { return spacing_s_; }
  /// The log's time of lab time 0, seconds; SampleTime(k) + origin_s() is row k's own time.
  /// 0 (the log's times are the lab's) while a CSV's usable times lie in [0, kMaxLabTime_s],
  /// and for an MCAP recording, whose times are a lab run's already. A CSV with times beyond
  /// (epoch seconds such as 1735689600.123) or before 0 is played from its first usable time:
  /// each sample at its distance from it, exact while the log spans less than its first time.
  double origin_s() const { return origin_s_; }
  /// Usable rows (samples of one pass).
  std::size_t samples() const { return t_s_.size(); }
  const std::vector<BadRow>& bad_rows() const { return bad_rows_; }
  /// Channels whose truth is the offline reference (empty: the log has truth for all).
  const std::vector<std::string>& reference_channels() const { return reference_channels_; }
  const ReferenceDesign& reference() const { return reference_; }
  const std::filesystem::path& file() const { return spec_.file; }
  /// True when the log is an MCAP recording (BadRow::line is then a sample number).
  bool mcap() const { return mcap_; }
  /// The recording's damage and skipped samples, "<file>: offset N: what" (empty: sound, CSV).
  const std::vector<std::string>& damage() const { return damage_; }
  /// What stands in for the truth, for people and the monitor: "offline estimate (M=2,
  /// T=0.05 s)", with " of x1, x2" when the log has truth for other channels; "" when every
  /// channel has its truth.
  std::string ReferenceText() const;

 private:
  RecordedSpec spec_;
  std::vector<double> t_s_;                        // usable rows
  std::vector<std::uint64_t> seq_;                 // their published seq (SampleSeq)
  std::vector<std::vector<double>> values_;        // [channel][row]
  std::vector<std::vector<TruthValue>> truth_;     // [channel][row]
  std::vector<BadRow> bad_rows_;
  std::vector<std::string> reference_channels_;
  std::vector<std::string> damage_;
  bool mcap_ = false;
  ReferenceDesign reference_;
  double spacing_s_ = 0.0;
  double origin_s_ = 0.0;
  double period_s_ = 0.0;  // one pass when looping: last - first + spacing
  std::size_t row_ = 0;    // current row of the current pass
  std::uint64_t pass_ = 0;
};

}  // namespace derivlab::plant

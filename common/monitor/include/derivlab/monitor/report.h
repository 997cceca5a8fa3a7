#pragma once
/// @file
/// What the monitor shows and leaves behind: the per-second table, report.json, the CSV of the
/// aligned signals and the PNG plots.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "derivlab/monitor/monitor.h"

namespace derivlab::monitor {

/// The table of every variant, one line each under a header: variant, channel, deriv, M, T,
/// received, RMSE, delay measured/predicted, noise measured/predicted, deadline misses,
/// latency p50/p99/max, sequence gaps, liveliness. Unknown figures print as "-".
/// With `max_rows` > 0 and more variants than that, only the `max_rows` with the largest RMSE
/// (unknown RMSE last), in that order, and a last line saying how many more there are and
/// that variants.csv and report.json hold them all.
std::string FormatTable(const std::vector<VariantSummary>& variants, std::size_t max_rows = 0);

/// Rows of the monitor's periodic table (derivlab-monitor): beyond this, the top by RMSE.
inline constexpr std::size_t kTableMaxRows = 40;

/// report.json's content: {"variants": [{id, channel, deriv, order, window_s, eval_offset_s,
/// received, matched, rmse, delay_measured_s, delay_predicted_s, noise_std_measured,
/// noise_std_predicted, error_std_aligned, deadline_misses, latency_p50_s, latency_p99_s,
/// latency_max_s, latency_count, sequence_gaps, liveliness_lost, liveliness, segments: [...]},
/// ...]}. Unknown (NaN) figures are null. `extra` entries are merged into the top level.
nlohmann::json ReportJson(const std::vector<VariantSummary>& variants,
                          const nlohmann::json& extra = nlohmann::json::object());

/// Files WriteOutputs produced.
struct OutputFiles {
  std::filesystem::path report_json;
  std::filesystem::path aligned_csv;
  std::filesystem::path variants_csv;
  std::vector<std::filesystem::path> plots;
  std::vector<std::string> warnings;  ///< e.g. a plot gnuplot could not draw
};

/// Writes report.json, variants.csv (one row per variant: id, channel, deriv, order, window_s,
/// family, received, matched, rmse, delay_measured_s, delay_predicted_s, noise_std_measured,
/// noise_std_predicted, deadline_misses, sequence_gaps, liveliness; unknown figures empty),
/// aligned.csv (seq, t_s and per variant <id>_estimate, <id>_truth,
/// <id>_error, one row per source sequence number recorded) and, when `plots` is set,
/// monitor_truth_vs_estimates.png (the last `plot_last_s` seconds) and monitor_error.png (which
/// say "reference" instead of "truth" when `extra` has a "reference") into
/// `dir` (created if needed). A failing plot is a warning, not an error; a report that cannot
/// be written throws std::runtime_error naming the file.
/// report.json holds `summaries` (monitor.Summaries(), taken by the caller so that it can
/// publish or print the very figures the report holds).
OutputFiles WriteOutputs(const std::filesystem::path& dir, const Monitor& monitor,
                         const std::vector<VariantSummary>& summaries,
                         const nlohmann::json& extra = nlohmann::json::object(),
                         bool plots = true, double plot_last_s = 1.0);

}  // namespace derivlab::monitor

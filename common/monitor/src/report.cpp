#include "derivlab/monitor/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "derivlab/plot/plot.h"
#include "derivlab/version.h"

namespace derivlab::monitor {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string Fmt(double v, const char* fmt, double scale = 1.0) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v * scale);
  return buf;
}

nlohmann::json SegmentJson(const SegmentSummary& s) {
  return {{"family", estimator::ToString(s.design.family)},
          {"params", s.params},
          {"deriv", s.design.deriv},
          {"order", s.design.order},
          {"window_s", s.design.window_s},
          {"eval_offset_s", s.design.eval_offset_s},
          {"first_seq", s.first_seq},
          {"last_seq", s.last_seq},
          {"estimates", s.estimates},
          {"matched", s.matched},
          {"rmse", Num(s.rmse)},
          {"delay_measured_s", Num(s.delay_measured_s)},
          {"delay_predicted_s", Num(s.predicted_delay_s)},
          {"delay_pairs", s.delay_pairs},
          {"noise_std_measured", Num(s.noise_std_measured)},
          {"noise_std_predicted", Num(s.predicted_std)},
          {"noise_mean", Num(s.noise_mean)},
          {"noise_samples", s.noise_samples},
          {"error_std_aligned", Num(s.error_std_aligned)}};
}
}  // namespace

// The columns up to "live" keep their places (scripts read received as the 6th word and
// live as the 17th); family and params follow.
std::string FormatTable(const std::vector<VariantSummary>& all, std::size_t max_rows) {
  // The rows shown: all of them, or the max_rows largest RMSEs (unknown ones last).
  std::vector<VariantSummary> top;
  const bool cut = max_rows > 0 && all.size() > max_rows;
  if (cut) {
    std::vector<std::size_t> idx(all.size());
    std::iota(idx.begin(), idx.end(), std::size_t{0});
    const auto key = [&](std::size_t i) { return std::isfinite(all[i].rmse) ? all[i].rmse : -1.0; };
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return key(a) > key(b); });
    for (std::size_t i = 0; i < max_rows; ++i) top.push_back(all[idx[i]]);
  }
  const std::vector<VariantSummary>& variants = cut ? top : all;
  std::ostringstream o;
  char line[512];
  std::snprintf(line, sizeof line,
                "%-12s %-4s %1s %1s %7s %8s %11s %17s %23s %6s %24s %6s %5s  %-11s %s\n", "variant", "ch",
                "j", "M", "T[ms]", "received", "RMSE", "delay meas/pred[ms]",
                "noise std meas/pred", "dlmiss", "latency p50/p99/max[us]", "gaps", "live", "family",
                "params");
  o << line;
  for (const VariantSummary& v : variants) {
    const std::string delay = Fmt(v.delay_measured_s, "%.2f", 1e3) + " / " +
                              Fmt(v.delay_predicted_s, "%.2f", 1e3);
    const std::string noise = Fmt(v.noise_std_measured, "%.4g") + " / " +
                              Fmt(v.noise_std_predicted, "%.4g");
    const std::string lat = Fmt(v.latency_p50_s, "%.0f", 1e6) + "/" +
                            Fmt(v.latency_p99_s, "%.0f", 1e6) + "/" +
                            Fmt(v.latency_max_s, "%.0f", 1e6);
    // M and T belong to the windowed families (ls, jacobi); the others show "-".
    const bool windowed = v.design.family == estimator::Family::kLeastSquares ||
                          v.design.family == estimator::Family::kJacobi;
    const std::string order = windowed ? std::to_string(v.design.order) : "-";
    const std::string window = windowed ? Fmt(v.design.window_s, "%.1f", 1e3) : "-";
    std::snprintf(line, sizeof line,
                  "%-12s %-4s %1d %1s %7s %8llu %11s %17s %23s %6llu %24s %6llu %5s  %-11s %s\n",
                  v.id.c_str(), v.channel.c_str(), v.design.deriv, order.c_str(), window.c_str(),
                  static_cast<unsigned long long>(v.received),
                  Fmt(v.rmse, "%.4g").c_str(), delay.c_str(), noise.c_str(),
                  static_cast<unsigned long long>(v.deadline_misses), lat.c_str(),
                  static_cast<unsigned long long>(v.sequence_gaps), ToString(v.liveliness),
                  estimator::ToString(v.design.family), v.params.c_str());
    o << line;
  }
  if (cut) {
    o << "... and " << all.size() - max_rows << " more variant(s): the " << max_rows
      << " largest RMSEs are shown; variants.csv and report.json hold all " << all.size() << "\n";
  }
  return o.str();
}

nlohmann::json ReportJson(const std::vector<VariantSummary>& variants, const nlohmann::json& extra) {
  nlohmann::json list = nlohmann::json::array();
  for (const VariantSummary& v : variants) {
    nlohmann::json segs = nlohmann::json::array();
    for (const SegmentSummary& s : v.segments) segs.push_back(SegmentJson(s));
    list.push_back({{"id", v.id},
                    {"channel", v.channel},
                    {"family", estimator::ToString(v.design.family)},
                    {"params", v.params},
                    {"deriv", v.design.deriv},
                    {"order", v.design.order},
                    {"window_s", v.design.window_s},
                    {"eval_offset_s", v.design.eval_offset_s},
                    {"received", v.received},
                    {"matched", v.matched},
                    {"not_ready", v.not_ready},
                    {"degraded", v.degraded},
                    {"input_rejected", v.rejected},
                    {"unmatched", v.unmatched},
                    {"rmse", Num(v.rmse)},
                    {"delay_measured_s", Num(v.delay_measured_s)},
                    {"delay_predicted_s", Num(v.delay_predicted_s)},
                    {"noise_std_measured", Num(v.noise_std_measured)},
                    {"noise_std_predicted", Num(v.noise_std_predicted)},
                    {"error_std_aligned", Num(v.error_std_aligned)},
                    {"deadline_misses", v.deadline_misses},
                    {"latency_p50_s", Num(v.latency_p50_s)},
                    {"latency_p99_s", Num(v.latency_p99_s)},
                    {"latency_max_s", Num(v.latency_max_s)},
                    {"latency_count", v.latency_count},
                    {"latency_exact", v.latency_exact},
                    {"estimator_latency_p50_s", Num(v.estimator_latency_p50_s)},
                    {"estimator_latency_p99_s", Num(v.estimator_latency_p99_s)},
                    {"sequence_gaps", v.sequence_gaps},
                    {"gap_events", v.gap_events},
                    {"duplicates", v.duplicates},
                    {"out_of_order", v.out_of_order},
                    {"source_gaps", v.source_gaps},
                    {"source_out_of_order", v.source_out_of_order},
                    {"liveliness_lost", v.liveliness_lost},
                    {"writer_changes", v.writer_changes},
                    {"liveliness", ToString(v.liveliness)},
                    {"segments", segs}});
  }
  nlohmann::json out = extra.is_object() ? extra : nlohmann::json::object();
  out["variants"] = list;
  out["derivlab_version"] = kVersion;
  return out;
}

OutputFiles WriteOutputs(const std::filesystem::path& dir, const Monitor& monitor,
                         const std::vector<VariantSummary>& summaries, const nlohmann::json& extra,
                         bool plots, double plot_last_s) {
  OutputFiles files;
  std::filesystem::create_directories(dir);

  files.variants_csv = dir / "variants.csv";
  {
    const std::filesystem::path tmp = dir / "variants.csv.tmp";
    std::ofstream f(tmp);
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
    const auto num = [](double v) { return std::isfinite(v) ? Fmt(v, "%.9g") : std::string(); };
    f << "id,channel,deriv,order,window_s,family,received,matched,rmse,delay_measured_s,"
         "delay_predicted_s,noise_std_measured,noise_std_predicted,deadline_misses,sequence_gaps,"
         "liveliness\n";
    for (const VariantSummary& v : summaries) {
      f << v.id << ',' << v.channel << ',' << v.design.deriv << ',' << v.design.order << ','
        << num(v.design.window_s) << ',' << estimator::ToString(v.design.family) << ','
        << v.received << ',' << v.matched << ',' << num(v.rmse) << ',' << num(v.delay_measured_s)
        << ',' << num(v.delay_predicted_s) << ',' << num(v.noise_std_measured) << ','
        << num(v.noise_std_predicted) << ',' << v.deadline_misses << ',' << v.sequence_gaps << ','
        << ToString(v.liveliness) << '\n';
    }
    f.close();
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
    std::filesystem::rename(tmp, files.variants_csv);
  }
  files.report_json = dir / "report.json";
  {
    const std::filesystem::path tmp = dir / "report.json.tmp";
    std::ofstream f(tmp);
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
    f << ReportJson(summaries, extra).dump(2) << "\n";
    f.close();
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
    std::filesystem::rename(tmp, files.report_json);  // readers never see half a report
  }

  // Aligned signals: one row per recorded source sequence number.
  std::map<std::uint64_t, std::size_t> row_of;
  for (const auto& t : monitor.trackers()) {
    for (const AlignedRow& r : t->record()) row_of.emplace(r.seq, 0);
  }
  std::size_t k = 0;
  for (auto& [seq, row] : row_of) row = k++;
  const std::size_t rows = row_of.size();
  std::vector<std::vector<double>> cols;
  std::vector<std::string> names{"seq", "t_s"};
  cols.emplace_back(rows, kNaN);
  cols.emplace_back(rows, kNaN);
  for (auto& [seq, row] : row_of) cols[0][row] = static_cast<double>(seq);
  for (const auto& t : monitor.trackers()) {
    names.push_back(t->id() + "_estimate");
    names.push_back(t->id() + "_truth");
    names.push_back(t->id() + "_error");
    const std::size_t c = cols.size();
    cols.emplace_back(rows, kNaN);
    cols.emplace_back(rows, kNaN);
    cols.emplace_back(rows, kNaN);
    for (const AlignedRow& r : t->record()) {
      const std::size_t row = row_of[r.seq];
      if (std::isnan(cols[1][row])) cols[1][row] = r.t_s;
      cols[c][row] = r.estimate;
      cols[c + 1][row] = r.truth;
      cols[c + 2][row] = r.estimate - r.truth;
    }
  }
  std::vector<const std::vector<double>*> ptrs;
  for (const auto& c : cols) ptrs.push_back(&c);
  files.aligned_csv = dir / "aligned.csv";
  plot::WriteCsv(files.aligned_csv, names, ptrs);

  if (!plots) return files;
  if (!plot::GnuplotAvailable()) {
    files.warnings.push_back("gnuplot with a PNG terminal is not available: no plots drawn");
    return files;
  }
  // A reference that stands in for the truth (report.json "reference") is named as such.
  const bool is_reference = extra.is_object() && extra.contains("reference") && extra["reference"].is_string();
  const std::string truth_word = is_reference ? "reference" : "truth";
  plot::Figure truth_fig{"derivlab monitor: " +
                             (is_reference ? "reference (" + extra["reference"].get<std::string>() + ", not the truth)"
                                           : std::string("truth")) +
                             " against each variant (last " + Fmt(plot_last_s, "%.2g") + " s)",
                         {}};
  plot::Panel err_panel{"estimate - " + truth_word, "t [s]", "error", {}};
  for (const auto& t : monitor.trackers()) {
    const auto& rec = t->record();
    if (rec.empty()) continue;
    const double t_end = rec.back().t_s;
    plot::Series tr{truth_word + " x^{(" + std::to_string(t->deriv()) + ")}", {}, {}};
    plot::Series es{t->id(), {}, {}};
    plot::Series er{t->id(), {}, {}};
    for (const AlignedRow& r : rec) {
      er.x.push_back(r.t_s);
      er.y.push_back(r.estimate - r.truth);
      if (r.t_s < t_end - plot_last_s) continue;
      tr.x.push_back(r.t_s);
      tr.y.push_back(r.truth);
      es.x.push_back(r.t_s);
      es.y.push_back(r.estimate);
    }
    truth_fig.panels.push_back(
        {t->id() + " (channel " + t->channel() + ")", "t [s]",
         "d^" + std::to_string(t->deriv()) + "x/dt^" + std::to_string(t->deriv()),
         {std::move(tr), std::move(es)}});
    err_panel.series.push_back(std::move(er));
  }
  if (truth_fig.panels.empty()) {
    files.warnings.push_back("no aligned estimates recorded: no plots drawn");
    return files;
  }
  const plot::Figure err_fig{"derivlab monitor: error over time", {std::move(err_panel)}};
  using Named = std::pair<std::string, const plot::Figure*>;
  for (const auto& [name, fig] : {Named{"monitor_truth_vs_estimates.png", &truth_fig},
                                  Named{"monitor_error.png", &err_fig}}) {
    try {
      plot::WritePng(dir / name, *fig);
      files.plots.push_back(dir / name);
    } catch (const std::exception& e) {
      files.warnings.push_back(e.what());
    }
  }
  return files;
}

}  // namespace derivlab::monitor

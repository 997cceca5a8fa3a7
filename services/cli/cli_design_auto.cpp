// derivlab design --auto: the design assistant of Section IV (analysis::RunDesignAssistant),
// optionally fed by σ and bounds estimated from a recording. This file checks the flags and
// prints.
#include "cli_design_auto.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>

#include <nlohmann/json.hpp>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/design_assistant.h"
#include "derivlab/analysis/estimate_signal.h"

namespace derivlab::cli {
namespace {

using analysis::AssistantResult;
using analysis::AssistantSpec;
using analysis::Candidate;

/// The flag of each field the assistant names in an estimator::DesignError.
std::string AutoFlag(const std::string& field) {
  if (field == "deriv") return "--deriv";
  if (field == "ts_s") return "--ts";
  if (field == "sigma") return "--sigma";
  if (field == "use") return "--use";
  if (field == "max_delay_s") return "--max-delay";
  if (field == "bound") return "--bound";
  if (field == "max_n") return "--max-window";
  return field;
}

template <typename Fn>
auto AutoChecked(Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const estimator::DesignError& e) {
    throw UsageError(e.Message(AutoFlag));
  }
}

/// "K:B" → (K, B); UsageError naming --bound and the text otherwise.
std::pair<int, double> ParseBound(const std::string& text) {
  const std::string what = "--bound " + text;
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    throw UsageError(what + " is not K:B (a derivative order K and a bound B >= |x^(K)|)");
  }
  const std::string k_text = text.substr(0, colon), b_text = text.substr(colon + 1);
  std::size_t used_k = 0, used_b = 0;
  int k = 0;
  double b = NAN;
  try {
    k = std::stoi(k_text, &used_k);
  } catch (const std::exception&) {
    used_k = 0;
  }
  try {
    b = std::stod(b_text, &used_b);
  } catch (const std::exception&) {
    used_b = 0;
  }
  if (used_k == 0 || used_k != k_text.size()) {
    throw UsageError(what + ": K '" + k_text + "' is not a whole number");
  }
  if (used_b == 0 || used_b != b_text.size()) {
    throw UsageError(what + ": B '" + b_text + "' is not a number");
  }
  return {k, b};
}

bool Given(const CLI::App& sub, const std::string& flag) {
  return sub.get_option(flag)->count() > 0;
}

/// σ and bounds from the recording of --from, and what was done, for printing.
struct FromRecording {
  double ts_s = 0.0;
  std::string ts_how;
  std::size_t samples = 0;
  analysis::RecordingEstimate estimate;
};

FromRecording ReadRecording(const AutoDesignArgs& a, const CLI::App& sub, int deriv) {
  const std::string what = "--from " + a.from;
  std::ifstream in(a.from);
  if (!in) throw UsageError(what + ": cannot open the file");
  std::vector<std::string> names{a.column};
  if (!a.time_column.empty()) names.push_back(a.time_column);
  analysis::CsvColumns csv;
  try {
    csv = analysis::ReadCsvColumns(in, a.from, names);
  } catch (const analysis::CsvError& e) {
    throw UsageError(what + " (--column " + a.column +
                     (a.time_column.empty() ? "" : ", --time-column " + a.time_column) +
                     "): " + e.what());
  }
  FromRecording r;
  std::vector<double> y;
  const bool ts_given = Given(sub, "--ts");
  if (!a.time_column.empty()) {
    const analysis::SignalRows rows = flags::Refused(
        what, [&] { return analysis::SortSignalRows(csv, a.time_column, a.column); });
    y = rows.used_y;
    const double spacing = analysis::MedianSpacing(rows.used_t_s);
    r.ts_how = "the median spacing of --time-column " + a.time_column;
    r.ts_s = spacing;
    if (rows.rejected() > 0) {
      r.ts_how += " (" + std::to_string(rows.rejected()) + " rows not usable were left out)";
    }
  } else {
    if (!ts_given) {
      throw UsageError(what + " has no --time-column: give --ts, the sampling time of its rows");
    }
    y = csv.column(a.column);
  }
  if (ts_given) {
    r.ts_s = sub.get_option("--ts")->as<double>();
    r.ts_how = "--ts";
  }
  flags::RequirePositive("--ts", r.ts_s, "seconds");
  r.samples = y.size();
  std::vector<int> ks;
  for (int k = deriv + 1; k <= estimator::kMaxOrder; ++k) ks.push_back(k);
  r.estimate = flags::Refused(what, [&] { return analysis::EstimateFromRecording(y, r.ts_s, ks); });
  return r;
}

std::string Fmt(double v) { return text::Num(v, 4); }

void PrintTable(const AssistantResult& r) {
  const Candidate& rec = r.recommended;
  std::vector<const analysis::OrderSearch*> usable;
  for (const auto& o : r.orders) {
    if (o.usable) usable.push_back(&o);
  }
  const bool centred = r.spec.use == analysis::DesignUse::kOffline;
  std::vector<int> ns;
  for (int k = -6; k <= 6; ++k) {
    int n = static_cast<int>(std::lround(rec.n * std::pow(2.0, k / 2.0)));
    if (centred && n % 2 != 0) ++n;
    if (k == 0) n = rec.n;
    if (n < 1 || n > r.spec.max_n) continue;
    if (ns.empty() || n > ns.back()) ns.push_back(n);
  }
  std::printf("\npredicted RMS error against T (bias with each derivative at its bound, exact noise)\n");
  std::printf("  %10s %7s", "T [s]", "n");
  for (const auto* o : usable) std::printf("   %9s", ("M = " + std::to_string(o->order)).c_str());
  std::printf("\n");
  for (int n : ns) {
    std::printf("  %10.4g %7d", n * r.spec.ts_s, n);
    for (const auto* o : usable) {
      const int lo = o->min_n, hi = o->max_n;
      std::optional<Candidate> c;
      if (n >= lo && n <= hi) c = analysis::PredictCandidate(r.spec, o->order, n);
      const bool mark = c && o->order == rec.order && n == rec.n;
      if (c) {
        std::printf("   %9.4g%s", c->predicted_rms, mark ? "*" : " ");
      } else {
        std::printf("   %9s ", "-");
      }
    }
    std::printf("\n");
  }
  std::printf("  (* the recommendation; - outside the windows the order may use)\n");
}

nlohmann::json CandidateJson(const Candidate& c) {
  return {{"order", c.order},       {"window_s", c.window_s}, {"n", c.n},
          {"predicted_rms", c.predicted_rms}, {"bias", c.bias},   {"noise", c.noise},
          {"delay_s", c.delay_s}};
}

}  // namespace

void AutoDesignArgs::Add(CLI::App* sub) {
  sub->add_flag("--auto", enabled,
                "design assistant (Section IV): recommend the order M and window T with the "
                "smallest predicted RMS error for --use, from --sigma and --bound (or --from)");
  only_auto.push_back(sub->add_option("--use", use, "with --auto: closed-loop, online or offline"));
  only_auto.push_back(sub->add_option("--max-delay", max_delay_s,
                                      "with --auto --use online: tolerable delay in seconds"));
  only_auto.push_back(sub->add_option("--bound", bounds,
                                      "with --auto: K:B, a bound B >= |x^(K)| on the K-th "
                                      "derivative of the signal (repeatable)"));
  only_auto.push_back(sub->add_option("--max-window", max_window_s,
                                      "with --auto: longest window searched in seconds "
                                      "(default 20000 sampling intervals)"));
  only_auto.push_back(sub->add_option("--from", from,
                                      "with --auto: estimate sigma and the bounds from this CSV "
                                      "recording"));
  only_auto.push_back(sub->add_option("--column", column, "with --from: the signal column")
                          ->capture_default_str());
  only_auto.push_back(sub->add_option("--time-column", time_column,
                                      "with --from: the time column (else rows are --ts apart)"));
  only_auto.push_back(sub->add_option("--out", out, "with --auto: output directory")
                          ->capture_default_str());
  only_auto.push_back(sub->add_flag("--no-plot", no_plot, "with --auto: write the CSV only"));
}

std::string AutoDesignArgs::GivenWithoutAuto() const {
  std::string given;
  for (const CLI::Option* o : only_auto) {
    if (o->count() > 0) given += (given.empty() ? "" : ", ") + o->get_name();
  }
  return given;
}

void RunAutoDesign(const AutoDesignArgs& a, const CLI::App& sub, int deriv, double ts_s,
                   double sigma, bool json) {
  for (const char* flag : {"--n", "--window", "--order", "--at", "--weights"}) {
    if (Given(sub, flag)) {
      throw UsageError(std::string(flag) + " does not go with --auto: the assistant chooses the "
                       "order and the window itself");
    }
  }
  if (a.use.empty()) throw UsageError("--auto needs --use closed-loop, online or offline");
  AssistantSpec spec;
  spec.deriv = deriv;
  spec.use = AutoChecked([&] { return analysis::ParseDesignUse(a.use); });
  if (Given(sub, "--max-delay")) spec.max_delay_s = a.max_delay_s;
  for (const std::string& b : a.bounds) {
    const auto [k, v] = ParseBound(b);
    if (spec.bounds.count(k) != 0) throw UsageError("--bound " + b + ": K = " + std::to_string(k) + " is given twice");
    spec.bounds[k] = v;
  }
  const bool sigma_given = Given(sub, "--sigma");
  std::optional<FromRecording> rec;
  spec.ts_s = ts_s;
  flags::RequirePositive("--ts", ts_s, "seconds");
  if (!a.from.empty()) {
    rec = ReadRecording(a, sub, deriv);
    spec.ts_s = rec->ts_s;
    if (!sigma_given) spec.sigma = rec->estimate.sigma;
    for (const auto& [k, b] : rec->estimate.bounds) spec.bounds.emplace(k, b);  // flags win
  } else if (!sigma_given) {
    throw UsageError("--auto needs --sigma (the sensor noise std) or --from a recording");
  }
  if (sigma_given) spec.sigma = sigma;
  if (Given(sub, "--max-window")) {
    flags::RequirePositive("--max-window", a.max_window_s, "seconds");
    const double n = std::floor(a.max_window_s / spec.ts_s + 1e-9);
    if (n < 1 || n > 1e7) {
      throw UsageError("--max-window " + flags::Num(a.max_window_s) + " is " + flags::Num(n) +
                       " sampling intervals of " + flags::Num(spec.ts_s) + " s, outside 1..10^7");
    }
    spec.max_n = static_cast<int>(n);
  }
  const AssistantResult r = AutoChecked([&] { return analysis::RunDesignAssistant(spec); });
  const Candidate& best = r.recommended;

  const std::filesystem::path dir(a.out);
  const std::string stem = "design_auto_d" + std::to_string(deriv);
  const std::filesystem::path csv = dir / (stem + ".csv");
  const std::filesystem::path png = dir / (stem + ".png");
  std::filesystem::create_directories(dir);
  analysis::WriteDesignAssistantCsv(csv, r);
  std::string plot_error;
  if (!a.no_plot) {
    try {
      analysis::WriteDesignAssistantPng(png, r);
    } catch (const std::exception& e) {
      plot_error = e.what();
    }
  }
  const bool wrote_png = !a.no_plot && plot_error.empty();

  if (json) {
    nlohmann::json j;
    j["recommended"] = {{"order", best.order},
                        {"window_s", best.window_s},
                        {"n", best.n},
                        {"predicted_rms", best.predicted_rms},
                        {"delay_s", best.delay_s}};
    j["candidates"] = nlohmann::json::array();
    j["best_per_order"] = nlohmann::json::array();
    j["skipped"] = nlohmann::json::array();
    for (const auto& o : r.orders) {
      if (!o.usable) {
        j["skipped"].push_back({{"order", o.order}, {"why", o.skipped_why}});
        continue;
      }
      nlohmann::json b = CandidateJson(o.best);
      b["bias_deriv"] = o.bias_deriv;
      b["at"] = o.at.ToString();
      b["at_edge"] = o.best_at_edge;
      j["best_per_order"].push_back(b);
      for (const Candidate& c : o.curve) j["candidates"].push_back(CandidateJson(c));
    }
    j["why"] = r.why;
    nlohmann::json in;
    in["deriv"] = spec.deriv;
    in["ts"] = spec.ts_s;
    in["sigma"] = spec.sigma;
    in["use"] = analysis::ToString(spec.use);
    in["max_delay_s"] = spec.max_delay_s ? nlohmann::json(*spec.max_delay_s) : nlohmann::json();
    in["max_n"] = spec.max_n;
    in["bounds"] = nlohmann::json::object();
    for (const auto& [k, b] : spec.bounds) in["bounds"][std::to_string(k)] = b;
    if (rec) {
      nlohmann::json f;
      f["file"] = a.from;
      f["column"] = a.column;
      f["samples"] = rec->samples;
      f["ts_how"] = rec->ts_how;
      f["sigma"] = rec->estimate.sigma;
      f["sigma_how"] = rec->estimate.sigma_how;
      f["sigma_used"] = sigma_given ? "--sigma" : "estimated";
      f["bounds"] = nlohmann::json::object();
      for (const auto& [k, b] : rec->estimate.bounds) f["bounds"][std::to_string(k)] = b;
      f["bound_how"] = nlohmann::json::object();
      for (const auto& [k, how] : rec->estimate.bound_how) f["bound_how"][std::to_string(k)] = how;
      in["from"] = f;
    }
    j["inputs"] = in;
    j["csv"] = csv.string();
    j["png"] = wrote_png ? png.string() : "";
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("design assistant (paper Section IV): derivative j = %d, Ts = %g s, sigma = %g, "
                "use %s%s\n",
                spec.deriv, spec.ts_s, spec.sigma, analysis::ToString(spec.use),
                spec.max_delay_s ? (", max delay " + Fmt(*spec.max_delay_s) + " s").c_str() : "");
    if (rec) {
      std::printf("from %s: %zu samples of column %s, Ts from %s\n", a.from.c_str(), rec->samples,
                  a.column.c_str(), rec->ts_how.c_str());
      std::printf("  %s%s\n", rec->estimate.sigma_how.c_str(),
                  sigma_given ? " (not used: --sigma given)" : "");
      for (const auto& [k, how] : rec->estimate.bound_how) {
        const bool overridden = rec->estimate.bounds.count(k) != 0 &&
                                spec.bounds.at(k) != rec->estimate.bounds.at(k);
        std::printf("  %s%s\n", how.c_str(), overridden ? " (not used: --bound given)" : "");
      }
    }
    std::printf("bounds used:");
    for (const auto& [k, b] : spec.bounds) std::printf(" |x^(%d)| <= %s", k, Fmt(b).c_str());
    std::printf("\n\nrecommended: M = %d, T = %s s (n = %d, %d samples), predicted RMS error %s, "
                "delay %s s\n",
                best.order, Fmt(best.window_s).c_str(), best.n, best.n + 1,
                Fmt(best.predicted_rms).c_str(), Fmt(best.delay_s).c_str());
    std::printf("  (bias %s, noise %s; evaluated at the %s of the window)\n", Fmt(best.bias).c_str(),
                Fmt(best.noise).c_str(),
                spec.use == analysis::DesignUse::kOffline ? "centre" : "newest sample");
    PrintTable(r);
    std::printf("\nwhy:\n");
    for (const std::string& w : r.why) std::printf("  - %s\n", w.c_str());
    std::printf("\nwrote %s%s\n", csv.string().c_str(),
                wrote_png ? (" and " + png.string()).c_str() : "");
  }
  if (!plot_error.empty()) {
    std::fprintf(stderr, "error: %s\n", plot_error.c_str());
    SetExitCode(1);
  }
}

}  // namespace derivlab::cli

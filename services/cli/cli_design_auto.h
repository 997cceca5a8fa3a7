#pragma once
/// @file
/// `derivlab design --auto`: the design assistant of Section IV (analysis::RunDesignAssistant)
/// from flags or from a recording; this part checks the flags and prints.

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace derivlab::cli {

/// The flags of `design --auto` beyond --deriv, --ts, --sigma and --json.
struct AutoDesignArgs {
  bool enabled = false;              ///< --auto
  std::string use;                   ///< --use
  double max_delay_s = 0.0;          ///< --max-delay
  std::vector<std::string> bounds;   ///< --bound K:B, repeatable
  double max_window_s = 0.0;         ///< --max-window
  std::string from;                  ///< --from FILE.csv
  std::string column = "y";          ///< --column
  std::string time_column;           ///< --time-column
  std::string out = "out";           ///< --out
  bool no_plot = false;              ///< --no-plot
  std::vector<CLI::Option*> only_auto;  ///< the options above that need --auto

  /// Adds the options to `sub` (this object must outlive the parse).
  void Add(CLI::App* sub);
  /// The --auto flags given without --auto, as "--use" (empty when none).
  std::string GivenWithoutAuto() const;
};

/// Runs the assistant and prints. `sub` is the design subcommand (for which flags were given).
/// Throws UsageError naming the flag and value for a bad one.
void RunAutoDesign(const AutoDesignArgs& a, const CLI::App& sub, int deriv, double ts_s,
                   double sigma, bool json);

}  // namespace derivlab::cli

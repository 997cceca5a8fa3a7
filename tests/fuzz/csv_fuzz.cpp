// libFuzzer harness: the path of `derivlab estimate --input FILE.csv` on arbitrary text: the
// CSV reader (columns t and x, RFC 4180), the sorting of the rows, the design on the median
// spacing, the batch estimate and the output CSV. Bad input must end in a CsvError or the
// documented std::runtime_error of SortSignalRows, never in a crash or another exception.
#include <cmath>
#include <cstdint>
#include <exception>
#include <sstream>
#include <string>

#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "fuzz_support.h"

namespace {

using namespace derivlab;

void Estimate(const analysis::CsvColumns& columns, std::size_t variant) {
  analysis::SignalRows rows;
  try {
    rows = analysis::SortSignalRows(columns, "t", "x");
  } catch (const std::runtime_error&) {
    return;  // fewer than 2 usable rows: named by the caller
  }
  for (std::size_t i = 1; i < rows.used_t_s.size(); ++i) {
    if (!(rows.used_t_s[i] > rows.used_t_s[i - 1])) fuzz::Fail("used rows not increasing in time");
  }
  if (rows.rows() != columns.rows()) fuzz::Fail("rows lost by SortSignalRows");
  estimator::StreamConfig config;
  config.ts_s = analysis::MedianSpacing(rows.used_t_s);
  if (!(config.ts_s > 0)) fuzz::Fail("median spacing not positive");
  // The options a user would pass: order 1..3, a window of a few median spacings.
  config.order = 1 + static_cast<int>(variant % 3);
  const std::optional<int> n =
      analysis::SamplesOnSpacing((4 + static_cast<double>(variant % 5)) * config.ts_s, config.ts_s);
  if (!n) return;
  config.n = *n;
  if (variant & 8) config.at = estimator::EvalPoint::Center();
  try {
    config.Validate();
  } catch (const std::exception&) {
    return;  // e.g. a spacing too small or too large for a design: refused with its value
  }
  const bool offline = variant & 16;
  const analysis::SignalEstimate e = analysis::EstimateSignal(
      std::move(rows), {.config = config,
                        .deriv = 1,
                        .mode = offline ? estimator::BatchMode::kOffline : estimator::BatchMode::kCausal,
                        .all = (variant & 32) != 0});
  if (e.ready + e.degraded + e.not_ready != e.rows.used_t_s.size())
    fuzz::Fail("estimate counts do not add up to the used rows");
  std::ostringstream out;
  analysis::WriteSignalEstimateCsv(out, e, "t", "x");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  analysis::CsvColumns columns;
  try {
    columns = analysis::ReadCsvColumns(in, "fuzz.csv", {"t", "x"});
  } catch (const analysis::CsvError& e) {
    if (std::string(e.what()).find("fuzz.csv") == std::string::npos)
      fuzz::Fail(std::string("CsvError does not name the source: ") + e.what());
    return 0;
  }
  if (columns.values.size() != 2 || columns.values[0].size() != columns.rows() ||
      columns.values[1].size() != columns.rows())
    fuzz::Fail("columns of different lengths");
  // The options come from the size, so a seed keeps its meaning as plain CSV text.
  Estimate(columns, size);
  return 0;
}

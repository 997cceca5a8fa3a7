#pragma once
/// @file
/// Reading numeric columns of a CSV file (a recorded signal) with errors that name the source,
/// the line, the column and the offending value.

#include <cstddef>
#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

namespace derivlab::analysis {

/// A CSV file could not be read: the message names the source and line ("rec.csv:17: ...").
class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The requested columns of a CSV file, one row per data line.
struct CsvColumns {
  std::string source;                       ///< the name used in messages (file or "stdin")
  std::vector<std::string> names;           ///< the requested columns, in request order
  std::vector<std::vector<double>> values;  ///< values[c][row]; NaN for empty/"nan"/"NA" fields
  std::vector<std::size_t> lines;           ///< 1-based source line of each row
  std::size_t rows() const { return lines.size(); }
  /// The values of column `name`; throws std::out_of_range if it was not requested.
  const std::vector<double>& column(const std::string& name) const;
};

/// Reads the columns `names` from CSV text. The first line that is neither blank nor a `#`
/// comment is the header (comma-separated names, surrounding spaces and double quotes are
/// stripped); blank and `#` lines are skipped everywhere. Fields of other columns are not
/// parsed, so they may hold text. A requested field that is empty, "nan", "NaN" or "NA" reads
/// as NaN (a missing value for the caller to count); "inf" reads as infinity.
/// Throws CsvError naming `source` and the line for: no header, a requested column missing
/// from the header, a row with too few fields, or a field that is not a number.
CsvColumns ReadCsvColumns(std::istream& in, const std::string& source,
                          const std::vector<std::string>& names);

}  // namespace derivlab::analysis

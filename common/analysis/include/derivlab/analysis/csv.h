#pragma once
/// @file
/// Reading numeric columns of a CSV file (a recorded signal) with errors that name the source,
/// the line, the column and the offending value: RFC 4180 records (quoted fields, "" inside
/// them, delimiters and line breaks inside quotes) with a chosen delimiter, and the writing of
/// a field so that such a reader reads it back.

#include <cstddef>
#include <istream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace derivlab::analysis {

/// A CSV file could not be read: the message names the source and line ("rec.csv:17: ...").
class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The field delimiter of `text` (a flag's value): one character, or "tab" / "\\t" for a tab.
/// Throws std::invalid_argument saying why for anything else: empty, more than one character,
/// a double quote, a line break (CR or LF), a NUL or '#' (which starts a comment line).
char ParseCsvDelimiter(std::string_view text);

/// Reads CSV records one at a time (RFC 4180): fields are separated by `delimiter`; a field
/// that starts with a double quote runs to the matching closing quote, with "" standing for one
/// quote, and may hold the delimiter and line breaks; spaces and tabs around a field (outside
/// its quotes) are not part of it, nor is a CR at the end of a line. Lines that are blank or
/// start with '#' are skipped between records.
class CsvRecordReader {
 public:
  /// `source` names the input in messages; `delimiter` as ParseCsvDelimiter returns it.
  CsvRecordReader(std::istream& in, std::string source, char delimiter = ',');
  /// The next record into `fields` (its storage is reused); false at the end of the input.
  /// Throws CsvError naming the source and line for: an unterminated quote (with the line it
  /// opened on), anything but spaces after a closing quote before the next delimiter, a quote
  /// inside an unquoted field, or a read error.
  bool Next(std::vector<std::string>& fields);
  /// The 1-based line the last record started on.
  std::size_t line() const { return record_line_; }
  const std::string& source() const { return source_; }

 private:
  std::istream& in_;
  std::string source_;
  char delimiter_;
  std::string text_;
  std::size_t line_ = 0;
  std::size_t record_line_ = 0;
};

/// `field` as one CSV field: unchanged, or in double quotes (inner quotes doubled) when it holds
/// the delimiter, a quote, a line break or leading/trailing spaces.
std::string CsvField(std::string_view field, char delimiter = ',');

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

/// Reads the columns `names` from CSV text (CsvRecordReader with `delimiter`). The first record
/// is the header (its names may be quoted); blank and `#` lines are skipped everywhere. Fields of other columns are not
/// parsed, so they may hold text. A requested field that is empty, "nan", "NaN" or "NA" reads
/// as NaN (a missing value for the caller to count); "inf" reads as infinity.
/// Throws CsvError naming `source` and the line for: no header, a requested column missing
/// from the header, a row with too few fields, a field that is not a number, or a record that
/// is not RFC 4180 (see CsvRecordReader::Next).
CsvColumns ReadCsvColumns(std::istream& in, const std::string& source,
                          const std::vector<std::string>& names, char delimiter = ',');

}  // namespace derivlab::analysis

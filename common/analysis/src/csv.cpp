#include "derivlab/analysis/csv.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace derivlab::analysis {
namespace {

// Spaces and tabs around a field are not part of it (a tab only when it is not the delimiter).
bool Blank(char c, char delimiter) { return (c == ' ' || c == '\t') && c != delimiter; }

bool Skippable(std::string_view line) {
  while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
  return line.empty() || line.front() == '#';
}

std::string Printable(char c) {
  if (c == '\t') return "a tab";
  if (static_cast<unsigned char>(c) < 0x20) return "character " + std::to_string(int(c));
  return std::string("'") + c + "'";
}

// Parses one numeric field; returns false when it is not a number.
bool ParseNumber(std::string_view field, double& out) {
  if (field.empty() || field == "nan" || field == "NaN" || field == "NAN" || field == "NA") {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  std::string_view f = field;
  if (f.front() == '+') f.remove_prefix(1);
  const char* end = f.data() + f.size();
  const auto [ptr, ec] = std::from_chars(f.data(), end, out);
  if (ec == std::errc::result_out_of_range) {
    // Overflow reads as ±infinity and underflow as (nearly) zero, as strtod does.
    const std::string s(f);
    out = std::strtod(s.c_str(), nullptr);
    return ptr == end;
  }
  return ec == std::errc() && ptr == end;
}

}  // namespace

char ParseCsvDelimiter(std::string_view text) {
  if (text == "tab" || text == "\\t") return '\t';
  if (text.empty()) throw std::invalid_argument("is empty (one character, or tab)");
  if (text.size() != 1) {
    throw std::invalid_argument("is " + std::to_string(text.size()) +
                                " characters, not one (or tab)");
  }
  const char c = text.front();
  if (c == '"') throw std::invalid_argument("is the double quote, which quotes fields");
  if (c == '\n' || c == '\r') throw std::invalid_argument("is a line break, which ends records");
  if (c == '\0') throw std::invalid_argument("is a NUL character");
  if (c == '#') throw std::invalid_argument("is '#', which starts a comment line");
  // A character that can be part of a number would split numbers silently ("0.5" at '.').
  if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-') {
    throw std::invalid_argument(std::string("is '") + c +
                                "', which can be part of a number (digits, letters, '.', '+', '-')");
  }
  return c;
}

CsvRecordReader::CsvRecordReader(std::istream& in, std::string source, char delimiter)
    : in_(in), source_(std::move(source)), delimiter_(delimiter) {}

bool CsvRecordReader::Next(std::vector<std::string>& fields) {
  // The next line that is not blank or a comment starts the record.
  do {
    if (!std::getline(in_, text_)) {
      if (in_.bad()) throw CsvError(source_ + ": read error after line " + std::to_string(line_));
      return false;
    }
    ++line_;
    if (!text_.empty() && text_.back() == '\r') text_.pop_back();
  } while (Skippable(text_));
  record_line_ = line_;
  auto where = [&] { return source_ + ":" + std::to_string(line_) + ": "; };

  std::size_t used = 0;  // fields of `fields` filled, so their storage is reused
  std::size_t i = 0;
  while (true) {
    if (used == fields.size()) fields.emplace_back();
    std::string& f = fields[used++];
    f.clear();
    const std::size_t number = used;  // 1-based, for messages
    while (i < text_.size() && Blank(text_[i], delimiter_)) ++i;
    if (i < text_.size() && text_[i] == '"') {
      // Quoted: up to the quote that is not doubled, across line breaks.
      const std::size_t opened = line_;
      ++i;
      while (true) {
        if (i == text_.size()) {
          std::string more;
          if (!std::getline(in_, more)) {
            throw CsvError(source_ + ":" + std::to_string(opened) + ": field " +
                           std::to_string(number) + ": the double quote opened on line " +
                           std::to_string(opened) + " is never closed");
          }
          ++line_;
          if (!more.empty() && more.back() == '\r') more.pop_back();
          f += '\n';
          text_ = std::move(more);
          i = 0;
          continue;
        }
        if (text_[i] != '"') {
          f += text_[i++];
        } else if (i + 1 < text_.size() && text_[i + 1] == '"') {
          f += '"';
          i += 2;
        } else {
          ++i;
          break;
        }
      }
      while (i < text_.size() && Blank(text_[i], delimiter_)) ++i;
      if (i < text_.size() && text_[i] != delimiter_) {
        throw CsvError(where() + "field " + std::to_string(number) + " (\"" + f +
                       "\"): " + Printable(text_[i]) +
                       " after its closing double quote (a quoted field ends at its quote; "
                       "write \"\" for a quote inside it)");
      }
    } else {
      const std::size_t begin = i;
      while (i < text_.size() && text_[i] != delimiter_) {
        if (text_[i] == '"') {
          throw CsvError(where() + "field " + std::to_string(number) + ": a double quote inside "
                         "an unquoted field (quote the whole field and write \"\" for the quote)");
        }
        ++i;
      }
      std::size_t stop = i;
      while (stop > begin && Blank(text_[stop - 1], delimiter_)) --stop;
      f.assign(text_, begin, stop - begin);
    }
    if (i >= text_.size()) break;
    ++i;  // the delimiter: another field follows (perhaps empty)
  }
  fields.resize(used);
  return true;
}

std::string CsvField(std::string_view field, char delimiter) {
  const bool quote =
      field.find_first_of(std::string{'"', '\n', '\r', delimiter}) != std::string_view::npos ||
      (!field.empty() && (Blank(field.front(), '\0') || Blank(field.back(), '\0') ||
                          field.front() == '#'));
  if (!quote) return std::string(field);
  std::string out = "\"";
  for (const char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + '"';
}

const std::vector<double>& CsvColumns::column(const std::string& name) const {
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (names[c] == name) return values[c];
  }
  throw std::out_of_range("CSV column '" + name + "' was not read");
}

CsvColumns ReadCsvColumns(std::istream& in, const std::string& source,
                          const std::vector<std::string>& names, char delimiter) {
  CsvColumns out;
  out.source = source;
  out.names = names;
  out.values.resize(names.size());

  CsvRecordReader reader(in, source, delimiter);
  std::vector<std::string> fields;
  if (!reader.Next(fields)) throw CsvError(source + ": no header line (the file is empty)");
  auto where = [&] { return source + ":" + std::to_string(reader.line()) + ": "; };
  std::vector<std::size_t> index(names.size());
  std::size_t needed_fields = 0;
  std::size_t widest = 0;  // the requested column furthest right
  for (std::size_t c = 0; c < names.size(); ++c) {
    const auto it = std::find(fields.begin(), fields.end(), names[c]);
    if (it == fields.end()) {
      std::string all;
      for (const auto& f : fields) all += (all.empty() ? "" : ", ") + f;
      throw CsvError(where() + "no column '" + names[c] + "' in the header (columns: " + all +
                     ")");
    }
    index[c] = static_cast<std::size_t>(it - fields.begin());
    if (index[c] + 1 > needed_fields) {
      needed_fields = index[c] + 1;
      widest = c;
    }
  }
  while (reader.Next(fields)) {
    if (fields.size() < needed_fields) {
      throw CsvError(where() + std::to_string(fields.size()) + " fields, but column '" +
                     names[widest] + "' is field " + std::to_string(needed_fields));
    }
    for (std::size_t c = 0; c < names.size(); ++c) {
      double v = 0.0;
      if (!ParseNumber(fields[index[c]], v)) {
        throw CsvError(where() + "column '" + names[c] + "': '" + fields[index[c]] +
                       "' is not a number");
      }
      out.values[c].push_back(v);
    }
    out.lines.push_back(reader.line());
  }
  return out;
}

}  // namespace derivlab::analysis

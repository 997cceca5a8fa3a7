#include "derivlab/analysis/csv.h"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <string_view>

namespace derivlab::analysis {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(Trim(line.substr(start)));
      return fields;
    }
    fields.push_back(Trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

bool Skippable(std::string_view line) {
  const std::string_view t = Trim(line);
  return t.empty() || t.front() == '#';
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

const std::vector<double>& CsvColumns::column(const std::string& name) const {
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (names[c] == name) return values[c];
  }
  throw std::out_of_range("CSV column '" + name + "' was not read");
}

CsvColumns ReadCsvColumns(std::istream& in, const std::string& source,
                          const std::vector<std::string>& names) {
  CsvColumns out;
  out.source = source;
  out.names = names;
  out.values.resize(names.size());

  std::string line;
  std::size_t line_no = 0;
  std::vector<std::size_t> index(names.size());
  std::size_t needed_fields = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (Skippable(line)) continue;
    const auto fields = Split(line);
    if (!have_header) {
      for (std::size_t c = 0; c < names.size(); ++c) {
        bool found = false;
        for (std::size_t f = 0; f < fields.size(); ++f) {
          if (fields[f] == names[c]) {
            index[c] = f;
            found = true;
            break;
          }
        }
        if (!found) {
          std::string all;
          for (auto f : fields) all += (all.empty() ? "" : ", ") + std::string(f);
          throw CsvError(source + ":" + std::to_string(line_no) + ": no column '" + names[c] +
                         "' in the header (columns: " + all + ")");
        }
        needed_fields = std::max(needed_fields, index[c] + 1);
      }
      have_header = true;
      continue;
    }
    if (fields.size() < needed_fields) {
      throw CsvError(source + ":" + std::to_string(line_no) + ": " +
                     std::to_string(fields.size()) + " fields, but column '" +
                     names[std::distance(index.begin(),
                                         std::max_element(index.begin(), index.end()))] +
                     "' is field " + std::to_string(needed_fields));
    }
    for (std::size_t c = 0; c < names.size(); ++c) {
      double v = 0.0;
      if (!ParseNumber(fields[index[c]], v)) {
        throw CsvError(source + ":" + std::to_string(line_no) + ": column '" + names[c] +
                       "': '" + std::string(fields[index[c]]) + "' is not a number");
      }
      out.values[c].push_back(v);
    }
    out.lines.push_back(line_no);
  }
  if (in.bad()) throw CsvError(source + ": read error after line " + std::to_string(line_no));
  if (!have_header) throw CsvError(source + ": no header line (the file is empty)");
  return out;
}

}  // namespace derivlab::analysis

#pragma once
/// @file
/// Config files are protobuf messages written as text format. Load one with LoadTextProto and
/// report bad values with FieldError, so every message names the file, the field and the value:
///
///     plant.textproto:3:9: Message type "derivlab.config.PlantConfig" has no field named "tss".
///     estimator.textproto: field "variant[1].order": value 0 is below deriv 1

#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>

#include <google/protobuf/message.h>

namespace derivlab::config {

/// A config file that cannot be read, parsed or validated; what() is the full user message.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses the text-format file `path` into `msg` (cleared first). Throws ConfigError
/// "FILE: cannot read: <reason>" or "FILE:LINE:COL: <parser message>" (1-based line/column),
/// listing every parse error, one per line; a bad value is prefixed with its field
/// ("plant.textproto:1:7: field \"ts_s\": Expected double, got: fast").
void ParseTextProtoFile(const std::filesystem::path& path, google::protobuf::Message& msg);

/// Parses `text` as if it were the file `name` (for tests and inline configs); same errors.
void ParseTextProto(const std::string& text, const std::string& name,
                    google::protobuf::Message& msg);

/// Loads the text-format file `path` into a new `Msg`. Throws ConfigError.
template <class Msg>
Msg LoadTextProto(const std::filesystem::path& path) {
  Msg msg;
  ParseTextProtoFile(path, msg);
  return msg;
}

/// Formats a validation error: `FILE: field "FIELD": value VALUE PROBLEM`.
template <class V>
std::string FieldErrorMessage(const std::filesystem::path& file, const std::string& field,
                              const V& value, const std::string& problem) {
  std::ostringstream os;
  os << file.string() << ": field \"" << field << "\": value ";
  if constexpr (std::is_convertible_v<V, std::string>) {
    os << '"' << std::string(value) << '"';
  } else {
    os << value;
  }
  os << ' ' << problem;
  return os.str();
}

/// Throws ConfigError(FieldErrorMessage(file, field, value, problem)).
template <class V>
[[noreturn]] void FieldError(const std::filesystem::path& file, const std::string& field,
                             const V& value, const std::string& problem) {
  throw ConfigError(FieldErrorMessage(file, field, value, problem));
}

/// Throws ConfigError `FILE: field "FIELD": is required (PROBLEM)` for a missing field.
[[noreturn]] void MissingField(const std::filesystem::path& file, const std::string& field,
                               const std::string& problem = "");

}  // namespace derivlab::config

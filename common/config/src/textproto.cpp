#include "derivlab/config/textproto.h"

#include <fstream>
#include <iterator>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

namespace derivlab::config {
namespace {

// The field a parse error at (line, column) (0-based) is about: the last `name:` before the
// column on that line ("" when there is none, e.g. an error in a field's name itself). A
// backward scan, linear in the line: a regex here recursed once per character of the line and
// overflowed the stack on a long value.
std::string FieldAt(const std::string& text, int line, int column) {
  std::size_t begin = 0;
  for (int l = 0; l < line && begin != std::string::npos; ++l) {
    begin = text.find('\n', begin);
    if (begin != std::string::npos) ++begin;
  }
  if (begin == std::string::npos || column < 0) return "";
  const std::string prefix = text.substr(begin, static_cast<std::size_t>(column));
  const auto is_space = [](char c) { return c == ' ' || (c >= '\t' && c <= '\r'); };
  const auto is_word = [](char c) {
    return c == '_' || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
  };
  // The field's name ends at the last ':', before blanks.
  std::size_t end = prefix.rfind(':');
  if (end == std::string::npos) return "";
  while (end > 0 && is_space(prefix[end - 1])) --end;
  std::size_t start = end;
  while (start > 0 && is_word(prefix[start - 1])) --start;
  // A name starts with a letter or '_': skip leading digits ("9abc:" names abc).
  while (start < end && prefix[start] >= '0' && prefix[start] <= '9') ++start;
  return prefix.substr(start, end - start);
}

class Collector : public google::protobuf::io::ErrorCollector {
 public:
  Collector(std::string name, const std::string& text) : name_(std::move(name)), source_(text) {}
  void AddError(int line, int column, const std::string& message) override {
    Add(line, column, message);
  }
  void AddWarning(int line, int column, const std::string& message) override {
    Add(line, column, "warning: " + message);
  }
  const std::string& text() const { return text_; }

 private:
  void Add(int line, int column, const std::string& message) {
    if (!text_.empty()) text_ += '\n';
    // The parser counts from 0; editors count from 1.
    text_ += name_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": ";
    // A bad value ("Expected double, got: fast") does not say whose: name the field.
    if (message.find("field") == std::string::npos) {
      const std::string field = FieldAt(source_, line, column);
      if (!field.empty()) text_ += "field \"" + field + "\": ";
    }
    text_ += message;
  }
  std::string name_;
  const std::string& source_;
  std::string text_;
};

}  // namespace

void ParseTextProto(const std::string& text, const std::string& name,
                    google::protobuf::Message& msg) {
  msg.Clear();
  Collector errors(name, text);
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &msg)) {
    throw ConfigError(errors.text().empty() ? name + ": cannot parse as " +
                                                  msg.GetDescriptor()->full_name()
                                            : errors.text());
  }
}

void ParseTextProtoFile(const std::filesystem::path& path, google::protobuf::Message& msg) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw ConfigError(path.string() + ": cannot read: " +
                      (std::filesystem::exists(path, ec) ? "not a regular file"
                                                         : "no such file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path.string() + ": cannot read: open failed");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ParseTextProto(text, path.string(), msg);
}

void MissingField(const std::filesystem::path& file, const std::string& field,
                  const std::string& problem) {
  std::string m = file.string() + ": field \"" + field + "\": is required";
  if (!problem.empty()) m += " (" + problem + ")";
  throw ConfigError(m);
}

}  // namespace derivlab::config

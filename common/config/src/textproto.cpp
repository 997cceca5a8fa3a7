#include "derivlab/config/textproto.h"

#include <fstream>
#include <iterator>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

namespace derivlab::config {
namespace {

class Collector : public google::protobuf::io::ErrorCollector {
 public:
  explicit Collector(std::string name) : name_(std::move(name)) {}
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
    text_ += name_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " +
             message;
  }
  std::string name_;
  std::string text_;
};

}  // namespace

void ParseTextProto(const std::string& text, const std::string& name,
                    google::protobuf::Message& msg) {
  msg.Clear();
  Collector errors(name);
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

// derivlab/config/textproto.h: config files are parsed once, and every refusal names the file,
// the field and the value.
#include "derivlab/config/textproto.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "plant.pb.h"

namespace derivlab::config {
namespace {

namespace fs = std::filesystem;

// A fresh directory of this test under the system's temp dir.
fs::path TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::temp_directory_path() /
                       ("derivlab-textproto-" + std::to_string(getpid()) + "-" + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path Write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string ErrorOf(const std::string& text, const std::string& name = "plant.textproto") {
  PlantConfig c;
  try {
    ParseTextProto(text, name, c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << text;
  return "";
}

TEST(LoadTextProto, ReadsEveryFieldOfTheFile) {
  const fs::path f = Write(TempDir(), "plant.textproto",
                           "name: \"p1\"\nts_s: 0.002\nchen { a: 10 x0: [1, 2, 3] }\n");
  const auto c = LoadTextProto<PlantConfig>(f);
  EXPECT_EQ(c.name(), "p1");
  EXPECT_DOUBLE_EQ(c.ts_s(), 0.002);
  ASSERT_TRUE(c.has_chen());
  EXPECT_DOUBLE_EQ(c.chen().a(), 10.0);
  ASSERT_EQ(c.chen().x0_size(), 3);
  EXPECT_DOUBLE_EQ(c.chen().x0(2), 3.0);
}

TEST(ParseTextProto, ClearsTheMessageFirst) {
  PlantConfig c;
  c.set_name("old");
  c.set_duration_s(5);
  ParseTextProto("ts_s: 0.001", "p.textproto", c);
  EXPECT_EQ(c.name(), "");
  EXPECT_EQ(c.duration_s(), 0.0);
}

TEST(ParseTextProto, AnUnknownFieldIsRefusedWithFileLineColumnAndItsName) {
  const std::string e = ErrorOf("name: \"p\"\n  tss: 0.001\n");
  EXPECT_EQ(e.rfind("plant.textproto:2:", 0), 0u) << e;  // the line counts from 1
  EXPECT_NE(e.find("\"tss\""), std::string::npos) << e;
  EXPECT_NE(e.find("derivlab.config.PlantConfig"), std::string::npos) << e;
}

TEST(ParseTextProto, ABadValueIsRefusedNamingFileFieldAndValue) {
  EXPECT_EQ(ErrorOf("ts_s: fast\n"), "plant.textproto:1:7: field \"ts_s\": Expected double, got: fast");
  const std::string nested = ErrorOf("ts_s: 0.001\nchen { a: 10 x0: [1, two, 3] }\n");
  EXPECT_EQ(nested.rfind("plant.textproto:2:", 0), 0u) << nested;
  EXPECT_NE(nested.find("field \"x0\""), std::string::npos) << nested;
  EXPECT_NE(nested.find("two"), std::string::npos) << nested;
  // An enum value names the field too (the parser reports where it stopped: the next token).
  const std::string en = ErrorOf("pacing: SLOWLY\n");
  EXPECT_EQ(en.rfind("plant.textproto:", 0), 0u) << en;
  EXPECT_NE(en.find("\"SLOWLY\""), std::string::npos) << en;
  EXPECT_NE(en.find("field \"pacing\""), std::string::npos) << en;
}

// A bad value after a long one on the same line: the field is found by a scan of the line,
// which once overflowed the stack (a recursive regex) on a line of 200 000 characters.
TEST(ParseTextProto, ABadValueAfterALongValueOnItsLineIsRefusedNamingTheField) {
  const std::string name(1'000'000, 'x');
  const std::string e = ErrorOf("name: \"" + name + "\" ts_s: fast\n");
  EXPECT_EQ(e.rfind("plant.textproto:1:", 0), 0u) << e.substr(0, 200);
  EXPECT_NE(e.find("field \"ts_s\": Expected double, got: fast"), std::string::npos) << e.substr(0, 200);
  // The name is the word before the line's last ':', blanks between them.
  EXPECT_NE(ErrorOf("ts_s   : fast\n").find("field \"ts_s\""), std::string::npos);
  EXPECT_NE(ErrorOf("name: \"a:b\" ts_s: fast\n").find("field \"ts_s\""), std::string::npos);
}

TEST(ParseTextProto, EveryErrorIsListedOnItsOwnLine) {
  const std::string e = ErrorOf("ts_s: 0.001\n}\n");
  EXPECT_EQ(e.rfind("plant.textproto:2:", 0), 0u) << e;
}

TEST(ParseTextProtoFile, AMissingFileNamesThePath) {
  const fs::path missing = TempDir() / "nowhere.textproto";
  PlantConfig c;
  try {
    ParseTextProtoFile(missing, c);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot read: no such file");
  }
  const fs::path dir = TempDir();
  try {
    ParseTextProtoFile(dir, c);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": cannot read: not a regular file");
  }
}

TEST(ParseTextProtoFile, ParseErrorsNameTheFilesPath) {
  const fs::path f = Write(TempDir(), "bad.textproto", "ts_s: 0.001\nwhat: 1\n");
  try {
    LoadTextProto<PlantConfig>(f);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(f.string() + ":2:", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"what\""), std::string::npos) << e.what();
  }
}

TEST(FieldError, NamesFileFieldValueAndProblem) {
  EXPECT_EQ(FieldErrorMessage("estimator.textproto", "variant[1].order", 0, "is below deriv 1"),
            "estimator.textproto: field \"variant[1].order\": value 0 is below deriv 1");
  // Text values are quoted, so an empty or spaced value stays visible.
  EXPECT_EQ(FieldErrorMessage("lab.textproto", "name", std::string("a b"), "has a space"),
            "lab.textproto: field \"name\": value \"a b\" has a space");
  EXPECT_EQ(FieldErrorMessage("p.textproto", "ts_s", -0.5, "is not > 0"),
            "p.textproto: field \"ts_s\": value -0.5 is not > 0");
  try {
    FieldError("p.textproto", "ts_s", -0.5, "is not > 0");
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "p.textproto: field \"ts_s\": value -0.5 is not > 0");
  }
}

TEST(MissingField, NamesFileAndFieldWithAnOptionalHint) {
  try {
    MissingField("monitor.textproto", "ts_s", "the plant's sampling period in seconds");
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "monitor.textproto: field \"ts_s\": is required (the plant's sampling period in seconds)");
  }
  try {
    MissingField("monitor.textproto", "ts_s");
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "monitor.textproto: field \"ts_s\": is required");
  }
}

}  // namespace
}  // namespace derivlab::config

// CSV columns: values, missing values, line numbers, and errors that name source, line, value.
#include "derivlab/analysis/csv.h"

#include <cmath>
#include <sstream>

#include <gtest/gtest.h>

namespace derivlab::analysis {
namespace {

std::string ErrorOf(const std::string& text, const std::vector<std::string>& names) {
  std::istringstream in(text);
  try {
    ReadCsvColumns(in, "rec.csv", names);
  } catch (const CsvError& e) {
    return e.what();
  }
  return "";
}

TEST(Csv, ReadsRequestedColumnsWithLineNumbers) {
  std::istringstream in(
      "# recorded by hand\n"
      "label, t ,\"y\"\r\n"
      "a,0.0,1.5\n"
      "\n"
      "b b,0.001,-2e-3\r\n"
      "c,+0.0025,  7  \n");
  const auto csv = ReadCsvColumns(in, "rec.csv", {"y", "t"});
  ASSERT_EQ(csv.rows(), 3u);
  EXPECT_EQ(csv.column("t"), (std::vector<double>{0.0, 0.001, 0.0025}));
  EXPECT_EQ(csv.column("y"), (std::vector<double>{1.5, -2e-3, 7.0}));
  EXPECT_EQ(csv.lines, (std::vector<std::size_t>{3, 5, 6}));
  EXPECT_EQ(csv.source, "rec.csv");
  EXPECT_THROW(csv.column("label"), std::out_of_range);
}

TEST(Csv, MissingValuesReadAsNaN) {
  std::istringstream in("t,y\n0,\n1,nan\n2,NA\n3,inf\n4,1\n");
  const auto csv = ReadCsvColumns(in, "rec.csv", {"t", "y"});
  const auto& y = csv.column("y");
  ASSERT_EQ(y.size(), 5u);
  EXPECT_TRUE(std::isnan(y[0]));
  EXPECT_TRUE(std::isnan(y[1]));
  EXPECT_TRUE(std::isnan(y[2]));
  EXPECT_TRUE(std::isinf(y[3]));
  EXPECT_EQ(y[4], 1.0);
}

TEST(Csv, NonNumericFieldNamesLineColumnAndValue) {
  const std::string e = ErrorOf("t,y\n0,1\n0.001,abc\n", {"t", "y"});
  EXPECT_NE(e.find("rec.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("'y'"), std::string::npos) << e;
  EXPECT_NE(e.find("abc"), std::string::npos) << e;
  // A number followed by junk is not a number either.
  EXPECT_NE(ErrorOf("t,y\n0,1.5x\n", {"t", "y"}).find("rec.csv:2"), std::string::npos);
}

TEST(Csv, StructuralErrorsNameTheProblem) {
  const std::string missing = ErrorOf("t,x\n0,1\n", {"t", "y"});
  EXPECT_NE(missing.find("no column 'y'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("t, x"), std::string::npos) << missing;
  const std::string short_row = ErrorOf("t,y\n0,1\n2\n", {"t", "y"});
  EXPECT_NE(short_row.find("rec.csv:3"), std::string::npos) << short_row;
  const std::string empty = ErrorOf("# only a comment\n\n", {"t"});
  EXPECT_NE(empty.find("no header"), std::string::npos) << empty;
}

TEST(Csv, OtherColumnsMayHoldText) {
  std::istringstream in("t,note,y\n0,started,1\n1,,2\n");
  const auto csv = ReadCsvColumns(in, "rec.csv", {"t", "y"});
  EXPECT_EQ(csv.column("y"), (std::vector<double>{1.0, 2.0}));
}

}  // namespace
}  // namespace derivlab::analysis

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

std::vector<std::vector<std::string>> Records(const std::string& text, char delimiter = ',') {
  std::istringstream in(text);
  CsvRecordReader reader(in, "rec.csv", delimiter);
  std::vector<std::vector<std::string>> out;
  std::vector<std::string> fields;
  while (reader.Next(fields)) out.push_back(fields);
  return out;
}

std::string RecordError(const std::string& text, char delimiter = ',') {
  try {
    Records(text, delimiter);
  } catch (const CsvError& e) {
    return e.what();
  }
  return "";
}

using Fields = std::vector<std::string>;

TEST(CsvRecord, QuotedFieldsPerRfc4180) {
  const auto r = Records(
      "a,\"b,c\",\"say \"\"hi\"\"\",,\"\"\r\n"
      "\"two\nlines\", x , \"q\" \n"
      "last,\n");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0], (Fields{"a", "b,c", "say \"hi\"", "", ""}));
  EXPECT_EQ(r[1], (Fields{"two\nlines", "x", "q"}));
  EXPECT_EQ(r[2], (Fields{"last", ""}));  // a trailing delimiter ends with an empty field
}

TEST(CsvRecord, LineNumbersCountLineBreaksInsideQuotes) {
  std::istringstream in("h1,h2\n\"a\nb\",1\n# note\n\nc,2\n");
  CsvRecordReader reader(in, "rec.csv");
  std::vector<std::string> f;
  std::vector<std::size_t> lines;
  while (reader.Next(f)) lines.push_back(reader.line());
  EXPECT_EQ(lines, (std::vector<std::size_t>{1, 2, 6}));
}

TEST(CsvRecord, OtherDelimiters) {
  EXPECT_EQ(Records("t;y\n0,5;\"1;2\"\n", ';'),
            (std::vector<Fields>{{"t", "y"}, {"0,5", "1;2"}}));
  // With a tab delimiter a tab is a separator, never trimmed away: an empty field stays.
  EXPECT_EQ(Records("t\t\ty\n", '\t'), (std::vector<Fields>{{"t", "", "y"}}));
}

TEST(CsvRecord, MalformedQuotesNameTheLine) {
  const std::string open = RecordError("t,y\n0,1\n1,\"2\n3,4\n");
  EXPECT_NE(open.find("rec.csv:3"), std::string::npos) << open;
  EXPECT_NE(open.find("never closed"), std::string::npos) << open;
  const std::string after = RecordError("t,y\n0,\"1\"x\n");
  EXPECT_NE(after.find("rec.csv:2"), std::string::npos) << after;
  EXPECT_NE(after.find("'x' after its closing double quote"), std::string::npos) << after;
  const std::string inside = RecordError("t,y\n0,1\"5\n");
  EXPECT_NE(inside.find("rec.csv:2"), std::string::npos) << inside;
  EXPECT_NE(inside.find("unquoted field"), std::string::npos) << inside;
}

TEST(Csv, QuotedHeaderAndValuesAndADelimiter) {
  std::istringstream in("\"time; s\";\"pos \"\"x\"\"\";note\n0;\"1.5\";\"a;b\"\n0.001;2;c\n");
  const auto csv = ReadCsvColumns(in, "rec.csv", {"time; s", "pos \"x\""}, ';');
  EXPECT_EQ(csv.column("time; s"), (std::vector<double>{0.0, 0.001}));
  EXPECT_EQ(csv.column("pos \"x\""), (std::vector<double>{1.5, 2.0}));
  EXPECT_EQ(csv.lines, (std::vector<std::size_t>{2, 3}));
}

TEST(Csv, MalformedQuoteInAnIgnoredColumnIsStillAnError) {
  const std::string e = ErrorOf("t,note,y\n0,\"ok\",1\n1,\"bad\"!,2\n", {"t", "y"});
  EXPECT_NE(e.find("rec.csv:3"), std::string::npos) << e;
}

TEST(CsvDelimiter, OneCharacterThatCannotBeConfused) {
  EXPECT_EQ(ParseCsvDelimiter(","), ',');
  EXPECT_EQ(ParseCsvDelimiter(";"), ';');
  EXPECT_EQ(ParseCsvDelimiter("tab"), '\t');
  EXPECT_EQ(ParseCsvDelimiter("\\t"), '\t');
  EXPECT_EQ(ParseCsvDelimiter("\t"), '\t');
  for (const char* bad : {"", ";;", "\"", "\n", "\r", "#", ".", "5", "e", "n", "-", "+"}) {
    EXPECT_THROW(ParseCsvDelimiter(bad), std::invalid_argument) << bad;
  }
}

TEST(CsvField, QuotesOnlyWhatNeedsIt) {
  EXPECT_EQ(CsvField("t"), "t");
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("a;b", ';'), "\"a;b\"");
  EXPECT_EQ(CsvField("a;b"), "a;b");
  EXPECT_EQ(CsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  // What CsvField writes, CsvRecordReader reads back.
  const Fields names{"x y", " lead", "a,b", "q\"", "two\nlines", "#c"};
  std::string line;
  for (const auto& n : names) line += (line.empty() ? "" : ",") + CsvField(n);
  EXPECT_EQ(Records(line + "\n"), (std::vector<Fields>{names}));
}

}  // namespace
}  // namespace derivlab::analysis

// derivlab/plot/plot.h: CSV beside every plot, and PNGs drawn by gnuplot.
#include "derivlab/plot/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

namespace derivlab::plot {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::temp_directory_path() /
                       ("derivlab-plot-" + std::to_string(getpid()) + "-" + info->name());
  fs::remove_all(dir);
  return dir;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(WriteCsv, WritesTheHeaderAndOneRowPerIndexWithNaNEmpty) {
  const fs::path csv = TempDir() / "sub" / "data.csv";  // missing folders are created
  const std::vector<double> t{0.0, 0.001, 0.002};
  const std::vector<double> x{1.5, NAN, -2.0};
  WriteCsv(csv, {"t_s", "x"}, {&t, &x});
  EXPECT_EQ(ReadFile(csv), "t_s,x\n0,1.5\n0.001,\n0.002,-2\n");
}

TEST(WriteCsv, ValuesRoundTripToTheLastDigit) {
  const fs::path csv = TempDir() / "exact.csv";
  const std::vector<double> v{0.1 + 0.2, 1.0 / 3.0, 6.02214076e23};
  WriteCsv(csv, {"v"}, {&v});
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "v");
  for (double expected : v) {
    std::getline(f, line);
    EXPECT_EQ(std::stod(line), expected) << line;
  }
}

TEST(WriteCsv, ColumnsOfDifferentLengthsAreRefusedNamingTheColumn) {
  const fs::path csv = TempDir() / "bad.csv";
  const std::vector<double> a{1, 2, 3}, b{1, 2};
  try {
    WriteCsv(csv, {"a", "b"}, {&a, &b});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), ("csv " + csv.string() + ": column 'b' has 2 rows, expected 3").c_str());
  }
  EXPECT_FALSE(fs::exists(csv));
  EXPECT_THROW(WriteCsv(csv, {"a"}, {&a, &b}), std::invalid_argument);  // names vs columns
}

TEST(WriteCsv, AnUnwritablePathIsAnError) {
  const std::vector<double> a{1};
  EXPECT_THROW(WriteCsv("/proc/derivlab-no-such-dir/x.csv", {"a"}, {&a}), std::exception);
}

Figure TwoPanels() {
  Figure f;
  f.title = "test \"figure\"";  // quotes in titles must not break the script
  Panel p1{"sine", "t (s)", "x", {}};
  Series s{"sin", {}, {}, false};
  for (int k = 0; k < 100; ++k) {
    s.x.push_back(k * 0.01);
    s.y.push_back(k == 50 ? NAN : std::sin(k * 0.1));  // a gap
  }
  p1.series.push_back(s);
  s.points = true;
  s.title = "points";
  p1.series.push_back(s);
  f.panels.push_back(p1);
  f.panels.push_back(Panel{"empty", "t (s)", "y", {}});  // drawn as "no data"
  f.width_px = 400;
  f.height_px_per_panel = 200;
  return f;
}

TEST(WritePng, DrawsAPngWhenGnuplotIsThere) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot with the pngcairo terminal is not installed";
  const fs::path png = TempDir() / "figure.png";
  WritePng(png, TwoPanels());
  ASSERT_TRUE(fs::exists(png));
  std::ifstream f(png, std::ios::binary);
  char magic[8] = {};
  f.read(magic, sizeof magic);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_GT(fs::file_size(png), 1000u);
  // Its script and error files are not left behind.
  EXPECT_FALSE(fs::exists(fs::path(png.string() + ".gp")));
  EXPECT_FALSE(fs::exists(fs::path(png.string() + ".err")));
}

TEST(WritePng, ABadFigureIsRefusedNamingTheFile) {
  const fs::path png = TempDir() / "bad.png";
  try {
    WritePng(png, Figure{});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), ("plot " + png.string() + ": no panels").c_str());
  }
  Figure f;
  f.panels.push_back(Panel{"p", "x", "y", {Series{"uneven", {1, 2}, {1}, false}}});
  try {
    WritePng(png, f);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'uneven'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(png));
}

// A category map of one cell and of several, with labels that gnuplot would read as formats.
TEST(WriteCategoryPng, DrawsTheMapWhenGnuplotIsThere) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot with the pngcairo terminal is not installed";
  for (const int n : {1, 3}) {
    const fs::path png = TempDir() / ("map" + std::to_string(n) + ".png");
    CategoryGrid g;
    g.title = "winner";
    g.categories = {"a", "b"};
    for (int i = 0; i < n; ++i) {
      g.rows.push_back("row " + std::to_string(i));
      g.columns.push_back("1 % noise " + std::to_string(i));
    }
    g.cells.assign(n, std::vector<int>(n, 1));
    g.cells[0][0] = -1;
    WriteCategoryPng(png, g);
    EXPECT_GT(fs::file_size(png), 1000u);
    EXPECT_FALSE(fs::exists(fs::path(png.string() + ".gp")));
  }
}

TEST(WriteCategoryPng, CellsThatDoNotFitAreRefused) {
  const fs::path png = TempDir() / "bad.png";
  CategoryGrid g;
  g.rows = {"r"};
  g.columns = {"c1", "c2"};
  g.categories = {"a"};
  g.cells = {{0}};
  EXPECT_THROW(WriteCategoryPng(png, g), std::invalid_argument);
  g.cells = {{0, 1}};  // category 1 does not exist
  EXPECT_THROW(WriteCategoryPng(png, g), std::invalid_argument);
  EXPECT_FALSE(fs::exists(png));
}

}  // namespace
}  // namespace derivlab::plot

#pragma once
/// @file
/// PNG plots drawn by gnuplot (Debian's gnuplot-nox), driven from C++, with the data written
/// beside the plot as CSV so anyone can re-plot it.

#include <filesystem>
#include <string>
#include <vector>

namespace derivlab::plot {

/// One curve: y against x, drawn as a line (or points when `points` is set).
struct Series {
  std::string title;
  std::vector<double> x;
  std::vector<double> y;  ///< NaN values leave a gap in the line
  bool points = false;
};

/// One panel (a set of axes) of a figure.
struct Panel {
  std::string title;
  std::string xlabel;
  std::string ylabel;
  std::vector<Series> series;
  bool log_x = false;  ///< logarithmic x axis (values ≤ 0 are not drawn)
  bool log_y = false;  ///< logarithmic y axis (values ≤ 0 are not drawn)
};

/// A figure: panels stacked vertically.
struct Figure {
  std::string title;
  std::vector<Panel> panels;
  int width_px = 1200;
  int height_px_per_panel = 420;
};

/// A map of categories: cell (row, column) coloured by its category, its name written in it.
struct CategoryGrid {
  std::string title;
  std::vector<std::string> rows;        ///< row labels, top to bottom
  std::vector<std::string> columns;     ///< column labels, left to right
  std::vector<std::string> categories;  ///< the categories' names (one colour each)
  std::vector<std::vector<int>> cells;  ///< cells[row][column]: index into categories, −1 none
  int cell_px = 90;
};

/// Renders `grid` to `png` with gnuplot. Throws std::invalid_argument for cells that do not
/// match rows × columns or name no category, std::runtime_error as WritePng.
void WriteCategoryPng(const std::filesystem::path& png, const CategoryGrid& grid);

/// True when a gnuplot with a PNG terminal can be run.
bool GnuplotAvailable();

/// Renders `figure` to `png` with gnuplot. Throws std::runtime_error naming the file when
/// gnuplot is missing or fails.
void WritePng(const std::filesystem::path& png, const Figure& figure);

/// Writes columns to CSV: a header line `names`, then one row per index; NaN is written as an
/// empty field. All columns must have the same length; throws std::invalid_argument otherwise,
/// std::runtime_error when the file cannot be written.
void WriteCsv(const std::filesystem::path& csv, const std::vector<std::string>& names,
              const std::vector<const std::vector<double>*>& columns);

}  // namespace derivlab::plot

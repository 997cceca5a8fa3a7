#include "derivlab/plot/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace derivlab::plot {
namespace {

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// Runs gnuplot on `script`, which writes `png`; throws std::runtime_error with gnuplot's
// message when it fails.
void RunGnuplot(const std::filesystem::path& png, const std::string& script_text) {
  // gnuplot reads the script from a file so its own error messages can be shown verbatim.
  std::filesystem::path script_path = png;
  script_path += ".gp";
  {
    std::ofstream f(script_path);
    if (!f) throw std::runtime_error("plot: cannot write " + script_path.string());
    f << script_text;
  }
  std::filesystem::path err_path = png;
  err_path += ".err";
  const std::string cmd = "gnuplot " + Quote(script_path.string()) + " 2>" +
                          Quote(err_path.string());
  const int rc = std::system(cmd.c_str());
  std::string err;
  {
    std::ifstream e(err_path);
    std::getline(e, err, '\0');
  }
  std::filesystem::remove(err_path);
  std::filesystem::remove(script_path);
  if (rc != 0) {
    throw std::runtime_error("plot " + png.string() + ": gnuplot failed (exit " +
                             std::to_string(rc) + ")" + (err.empty() ? "" : ": " + err));
  }
}

}  // namespace

bool GnuplotAvailable() {
  return std::system("gnuplot -e 'set terminal pngcairo' >/dev/null 2>&1") == 0;
}

void WritePng(const std::filesystem::path& png, const Figure& figure) {
  if (figure.panels.empty()) throw std::invalid_argument("plot " + png.string() + ": no panels");
  if (!png.parent_path().empty()) std::filesystem::create_directories(png.parent_path());
  // Inline data blocks keep the script self-contained; one block per series.
  std::ostringstream script;
  script.precision(10);
  const int height = figure.height_px_per_panel * static_cast<int>(figure.panels.size());
  script << "set terminal pngcairo size " << figure.width_px << "," << height
         << " enhanced font 'Sans,10'\n";
  script << "set output " << Quote(png.string()) << "\n";
  script << "set datafile missing 'nan'\nset grid\nset key outside right top\n";
  int block = 0;
  for (const Panel& p : figure.panels) {
    for (const Series& s : p.series) {
      if (s.x.size() != s.y.size()) {
        throw std::invalid_argument("plot " + png.string() + ": series '" + s.title +
                                    "' has x and y of different lengths");
      }
      script << "$D" << block++ << " << EOD\n";
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (std::isfinite(s.y[i])) {
          script << s.x[i] << ' ' << s.y[i] << '\n';
        } else {
          script << '\n';  // a blank line breaks the line at a missing value
        }
      }
      script << "EOD\n";
    }
  }
  script << "set multiplot layout " << figure.panels.size() << ",1 title "
         << Quote(figure.title) << "\n";
  block = 0;
  for (const Panel& p : figure.panels) {
    script << "set title " << Quote(p.title) << "\nset xlabel " << Quote(p.xlabel)
           << "\nset ylabel " << Quote(p.ylabel) << "\n";
    script << "unset logscale\n";
    if (p.log_x) script << "set logscale x\n";
    if (p.log_y) script << "set logscale y\n";
    if (p.series.empty()) {
      // Fixed ranges: without them gnuplot refuses a plot with no points at all.
      script << "set label 1 'no data' at graph 0.5,0.5 center\nplot [0:1][0:1] NaN notitle\n"
                "unset label 1\n";
      continue;
    }
    script << "plot ";
    for (std::size_t i = 0; i < p.series.size(); ++i) {
      const Series& s = p.series[i];
      script << (i ? ", " : "") << "$D" << block++ << " using 1:2 with "
             << (s.points ? "points pt 7 ps 0.4" : "lines lw 1.5") << " title "
             << Quote(s.title);
    }
    script << "\n";
  }
  script << "unset multiplot\nset output\n";

  RunGnuplot(png, script.str());
}

void WriteCategoryPng(const std::filesystem::path& png, const CategoryGrid& grid) {
  const std::size_t nr = grid.rows.size(), nc = grid.columns.size(), nk = grid.categories.size();
  if (nr == 0 || nc == 0 || nk == 0 || grid.cells.size() != nr) {
    throw std::invalid_argument("plot " + png.string() + ": cells do not match rows x columns");
  }
  for (const auto& row : grid.cells) {
    if (row.size() != nc) {
      throw std::invalid_argument("plot " + png.string() + ": cells do not match rows x columns");
    }
    for (int c : row) {
      if (c < -1 || c >= static_cast<int>(nk)) {
        throw std::invalid_argument("plot " + png.string() + ": cell category " +
                                    std::to_string(c) + " is not one of " + std::to_string(nk));
      }
    }
  }
  if (!png.parent_path().empty()) std::filesystem::create_directories(png.parent_path());
  // A qualitative palette (Okabe-Ito), one colour per category, repeated when there are more.
  static const char* kColours[] = {"#E69F00", "#56B4E9", "#009E73", "#F0E442",
                                   "#0072B2", "#D55E00", "#CC79A7", "#999999"};
  // Tic labels are format strings to gnuplot: a literal % must be doubled.
  const auto tic = [](const std::string& label) {
    std::string out;
    for (char c : label) out += c == '%' ? std::string("%%") : std::string(1, c);
    return Quote(out);
  };
  std::ostringstream script;
  const int width = std::max(640, 300 + grid.cell_px * static_cast<int>(nc));
  const int height = 240 + grid.cell_px * static_cast<int>(nr) / 2;
  script << "set terminal pngcairo size " << width << "," << height
         << " enhanced font 'Sans,10'\n";
  script << "set output " << Quote(png.string()) << "\n";
  script << "set title " << Quote(grid.title) << "\nset key outside right top\n";
  script << "set xrange [-0.5:" << nc - 0.5 << "]\nset yrange [" << nr - 0.5 << ":-0.5]\n";
  script << "set xtics rotate by 40 right (";
  for (std::size_t c = 0; c < nc; ++c) script << (c ? ", " : "") << tic(grid.columns[c]) << " " << c;
  script << ")\nset ytics (";
  for (std::size_t r = 0; r < nr; ++r) script << (r ? ", " : "") << tic(grid.rows[r]) << " " << r;
  script << ")\n";
  // One filled rectangle and one label per cell.
  int object = 1;
  for (std::size_t r = 0; r < nr; ++r) {
    for (std::size_t c = 0; c < nc; ++c) {
      const int k = grid.cells[r][c];
      script << "set object " << object++ << " rect from " << c - 0.5 << "," << r - 0.5 << " to "
             << c + 0.5 << "," << r + 0.5 << " fc rgb " << Quote(k < 0 ? "#FFFFFF" : kColours[k % 8])
             << " fs solid 1.0 border lc rgb '#FFFFFF' behind\n";
      script << "set label " << object << " " << Quote(k < 0 ? std::string("-") : grid.categories[k])
             << " at " << c << "," << r << " center font 'Sans,9' front\n";
    }
  }
  // The key: one invisible series per category in its colour.
  script << "plot ";
  for (std::size_t k = 0; k < nk; ++k) {
    script << (k ? ", " : "") << "NaN with boxes fs solid 1.0 lc rgb " << Quote(kColours[k % 8])
           << " title " << Quote(grid.categories[k]);
  }
  script << "\nset output\n";
  RunGnuplot(png, script.str());
}

void WriteCsv(const std::filesystem::path& csv, const std::vector<std::string>& names,
              const std::vector<const std::vector<double>*>& columns) {
  if (names.size() != columns.size()) {
    throw std::invalid_argument("csv " + csv.string() + ": names and columns differ in count");
  }
  const std::size_t rows = columns.empty() ? 0 : columns.front()->size();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c]->size() != rows) {
      throw std::invalid_argument("csv " + csv.string() + ": column '" + names[c] + "' has " +
                                  std::to_string(columns[c]->size()) + " rows, expected " +
                                  std::to_string(rows));
    }
  }
  if (!csv.parent_path().empty()) std::filesystem::create_directories(csv.parent_path());
  std::ofstream f(csv);
  if (!f) throw std::runtime_error("csv: cannot write " + csv.string());
  for (std::size_t c = 0; c < names.size(); ++c) f << (c ? "," : "") << names[c];
  f << '\n';
  char buf[32];
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c) f << ',';
      const double v = (*columns[c])[r];
      if (std::isfinite(v)) {
        std::snprintf(buf, sizeof buf, "%.17g", v);
        f << buf;
      }
    }
    f << '\n';
  }
  if (!f) throw std::runtime_error("csv: write to " + csv.string() + " failed");
}

}  // namespace derivlab::plot

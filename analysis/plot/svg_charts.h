#pragma once
// Line charts with a spread band (learning curves over seeds) and grouped bar charts with
// error bars (the pooled SMS view), as standalone SVG files.
#include <string>
#include <vector>

namespace metarl {

struct LineSeries {
  std::string name;
  std::vector<double> x, mean, lo, hi;  // lo/hi: the band (e.g. mean ± std); may be empty
  int colour = -1;                      // series_colour(colour); -1: by its position in the chart
};

struct ReferenceLine {
  std::string name;
  double y = 0;
};

struct LineChart {
  std::string title, x_label, y_label;
  std::vector<LineSeries> series;
  std::vector<ReferenceLine> references;  // horizontal dashed lines (Bayes-optimal, random)
};

std::string render_svg(const LineChart& chart);

struct BarChart {
  std::string title, y_label;
  std::vector<std::string> groups;                // along x
  std::vector<std::string> series;                // one bar per series in every group
  std::vector<std::vector<double>> value, error;  // [series][group]; NaN: no bar
  bool nonnegative = false;                       // the quantity cannot be negative: error bars stop at 0
};

std::string render_svg(const BarChart& chart);

// The colour of series i (shared by both charts, so an agent kind keeps its colour).
std::string series_colour(size_t i);

}  // namespace metarl

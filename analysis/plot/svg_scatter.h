#pragma once
// A scatter plot as a standalone SVG file (no plotting library): points coloured by a
// continuous value (with a colour bar) or by a category (with a legend), and one trajectory
// drawn over them in black.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace metarl {

struct ScatterPlot {
  std::string title, x_label, y_label;
  Eigen::MatrixXd points;       // [n, 2]
  std::vector<double> values;   // continuous colouring, one per point; or
  std::string value_label;      //   what the value is ("P(arm-2)", "velocity")
  std::vector<int> categories;  // categorical colouring, one per point
  std::vector<std::string> category_names;
  Eigen::MatrixXd trajectory;  // [m, 2]: one episode, in order, drawn as a black line
};

// Category colours from a fixed palette that has no black: black is the example trajectory's.
std::string category_colour(int category);

std::string render_svg(const ScatterPlot& plot);

}  // namespace metarl

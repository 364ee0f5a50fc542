#include "analysis/plot/svg_scatter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "analysis/plot/svg_text.h"
#include "core/error.h"

namespace metarl {

namespace {
constexpr double kWidth = 560, kHeight = 440, kLeft = 70, kRight = 130, kTop = 40, kBottom = 60;

using svg::escape;
using svg::fmt;
using svg::tick;

// Blue (low) through grey to red (high): readable for "probability of the second action".
std::string ramp(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.5, 0.0, 1.0);
  const double lo[3] = {33, 102, 172}, mid[3] = {200, 200, 200}, hi[3] = {178, 24, 43};
  double c[3];
  for (int i = 0; i < 3; ++i)
    c[i] = t < 0.5 ? lo[i] + (mid[i] - lo[i]) * 2 * t : mid[i] + (hi[i] - mid[i]) * (2 * t - 1);
  char buf[16];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(c[0]), static_cast<int>(c[1]),
                static_cast<int>(c[2]));
  return buf;
}
}  // namespace

std::string category_colour(int category) {
  static const char* palette[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                                  "#e377c2", "#bcbd22", "#17becf", "#7f7f7f", "#aec7e8"};
  return palette[static_cast<size_t>(category) % (sizeof palette / sizeof *palette)];
}

std::string render_svg(const ScatterPlot& p) {
  const Eigen::Index n = p.points.rows();
  if (p.points.cols() != 2) throw Error("scatter plot: points must have 2 columns");
  if (p.trajectory.rows() > 0 && p.trajectory.cols() != 2)
    throw Error("scatter plot: the trajectory must have 2 columns");
  const bool categorical = !p.categories.empty();
  if ((categorical && static_cast<Eigen::Index>(p.categories.size()) != n) ||
      (!categorical && static_cast<Eigen::Index>(p.values.size()) != n))
    throw Error("scatter plot: one colour value or category per point is needed");
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (n > 0 || p.trajectory.rows() > 0) {
    Eigen::MatrixXd all(n + p.trajectory.rows(), 2);
    all << p.points, p.trajectory;
    x0 = all.col(0).minCoeff(), x1 = all.col(0).maxCoeff();
    y0 = all.col(1).minCoeff(), y1 = all.col(1).maxCoeff();
  }
  // A degenerate axis (all points on a line) still gets a visible range.
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double pad_x = 0.04 * (x1 - x0), pad_y = 0.04 * (y1 - y0);
  const svg::Ticks tx = svg::nice_ticks(x0 - pad_x, x1 + pad_x), ty = svg::nice_ticks(y0 - pad_y, y1 + pad_y);
  x0 = tx.values.front(), x1 = tx.values.back(), y0 = ty.values.front(), y1 = ty.values.back();
  const double pw = kWidth - kLeft - kRight, ph = kHeight - kTop - kBottom;
  auto sx = [&](double x) { return kLeft + (x - x0) / (x1 - x0) * pw; };
  auto sy = [&](double y) { return kTop + ph - (y - y0) / (y1 - y0) * ph; };
  double v0 = 0, v1 = 1;
  if (!categorical && n > 0) {
    v0 = *std::min_element(p.values.begin(), p.values.end());
    v1 = *std::max_element(p.values.begin(), p.values.end());
    if (v1 - v0 < 1e-12) v0 -= 0.5, v1 += 0.5;
  }

  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth << "\" height=\"" << kHeight
    << "\" viewBox=\"0 0 " << kWidth << " " << kHeight << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << kWidth / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">" << escape(p.title)
    << "</text>\n"
    << "<rect x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (double fx : tx.values)
    s << "<text x=\"" << fmt(sx(fx)) << "\" y=\"" << fmt(kTop + ph + 16) << "\" text-anchor=\"middle\">"
      << tick(fx, tx.step) << "</text>\n";
  for (double fy : ty.values)
    s << "<text x=\"" << fmt(kLeft - 6) << "\" y=\"" << fmt(sy(fy) + 4) << "\" text-anchor=\"end\">"
      << tick(fy, ty.step) << "</text>\n";
  s << "<text x=\"" << fmt(kLeft + pw / 2) << "\" y=\"" << fmt(kHeight - 18) << "\" text-anchor=\"middle\">"
    << escape(p.x_label) << "</text>\n"
    << "<text transform=\"translate(18," << fmt(kTop + ph / 2) << ") rotate(-90)\" text-anchor=\"middle\">"
    << escape(p.y_label) << "</text>\n";
  s << "<g id=\"points\" fill-opacity=\"0.7\">\n";
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string colour = categorical ? category_colour(p.categories[i]) : ramp((p.values[i] - v0) / (v1 - v0));
    s << "<circle cx=\"" << fmt(sx(p.points(i, 0))) << "\" cy=\"" << fmt(sy(p.points(i, 1))) << "\" r=\"2.2\" fill=\""
      << colour << "\"/>\n";
  }
  s << "</g>\n";
  if (p.trajectory.rows() > 0) {
    s << "<polyline id=\"trajectory\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\" points=\"";
    for (Eigen::Index r = 0; r < p.trajectory.rows(); ++r)
      s << fmt(sx(p.trajectory(r, 0))) << "," << fmt(sy(p.trajectory(r, 1))) << " ";
    s << "\"/>\n";
    // Its start, so the direction of travel can be read.
    s << "<circle id=\"trajectory-start\" cx=\"" << fmt(sx(p.trajectory(0, 0))) << "\" cy=\""
      << fmt(sy(p.trajectory(0, 1))) << "\" r=\"4\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\"/>\n";
  }
  const double lx = kLeft + pw + 18;
  if (categorical) {
    for (size_t c = 0; c < p.category_names.size(); ++c) {
      const double y = kTop + 10 + 18 * static_cast<double>(c);
      s << "<rect x=\"" << fmt(lx) << "\" y=\"" << fmt(y - 9) << "\" width=\"10\" height=\"10\" fill=\""
        << category_colour(static_cast<int>(c)) << "\"/>\n"
        << "<text x=\"" << fmt(lx + 16) << "\" y=\"" << fmt(y) << "\">" << escape(p.category_names[c]) << "</text>\n";
    }
  } else {
    const int steps = 20;
    const double bar_h = ph * 0.8, step_h = bar_h / steps;
    for (int i = 0; i < steps; ++i)
      s << "<rect x=\"" << fmt(lx) << "\" y=\"" << fmt(kTop + 20 + step_h * (steps - 1 - i))
        << "\" width=\"14\" height=\"" << fmt(step_h + 0.5) << "\" fill=\"" << ramp((i + 0.5) / steps) << "\"/>\n";
    s << "<text x=\"" << fmt(lx) << "\" y=\"" << fmt(kTop + 12) << "\">" << escape(p.value_label) << "</text>\n"
      << "<text x=\"" << fmt(lx + 18) << "\" y=\"" << fmt(kTop + 24) << "\">" << tick(v1) << "</text>\n"
      << "<text x=\"" << fmt(lx + 18) << "\" y=\"" << fmt(kTop + 20 + bar_h) << "\">" << tick(v0) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace metarl

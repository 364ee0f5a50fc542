// PCA against data whose principal directions are known, and the SVG writer's output.
#include <gtest/gtest.h>

#include <regex>

#include "metarl/core/rng.h"
#include "pca/pca.h"
#include "plot/svg_scatter.h"

namespace metarl {
namespace {

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(Pca, RecoversKnownDirectionsAndVariances) {
  // Points spread along u (sd 3) and v (sd 1) in 4-D, u and v orthonormal, plus a constant.
  Eigen::Vector4d u(1, 1, 0, 0), v(0, 0, 1, -1);
  u.normalize();
  v.normalize();
  Rng rng(1, "pca", 0);
  const int n = 20000;
  Eigen::MatrixXd x(n, 4);
  for (int i = 0; i < n; ++i)
    x.row(i) = (3 * rng.normal() * u + rng.normal() * v + Eigen::Vector4d(5, -2, 1, 0)).transpose();
  const Pca p = fit_pca(x, 2);
  EXPECT_NEAR(std::abs(p.components.col(0).dot(u)), 1.0, 1e-3);
  EXPECT_NEAR(std::abs(p.components.col(1).dot(v)), 1.0, 1e-3);
  EXPECT_NEAR(p.explained(0), 0.9, 0.01);
  EXPECT_NEAR(p.explained(1), 0.1, 0.01);
  // The sign rule: the largest loading of each component is positive.
  for (int c = 0; c < 2; ++c) {
    Eigen::Index arg = 0;
    p.components.col(c).cwiseAbs().maxCoeff(&arg);
    EXPECT_GT(p.components(arg, c), 0);
  }
  const Eigen::MatrixXd z = p.project(x);
  EXPECT_NEAR(z.col(0).mean(), 0, 1e-9);
  EXPECT_NEAR(std::sqrt(z.col(0).squaredNorm() / n), 3, 0.05);
}

TEST(Pca, OneDimensionalDataHasAZeroSecondComponent) {
  Eigen::MatrixXd x(5, 1);
  x << 0, 1, 2, 3, 4;
  const Pca p = fit_pca(x, 2);
  EXPECT_NEAR(p.explained(0), 1.0, 1e-12);
  EXPECT_EQ(p.explained(1), 0.0);
  EXPECT_EQ(p.project(x).col(1).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Svg, ScatterIsWellFormedWithOneCirclePerPoint) {
  ScatterPlot plot;
  plot.title = "a <title> & more";
  plot.points = Eigen::MatrixXd::Random(37, 2);
  for (int i = 0; i < 37; ++i) plot.values.push_back(i / 36.0);
  plot.value_label = "P(arm-2)";
  plot.trajectory = plot.points.topRows(5);
  const std::string svg = render_svg(plot);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("</svg>\n"), std::string::npos);
  EXPECT_NE(svg.find("a &lt;title&gt; &amp; more"), std::string::npos);
  const size_t begin = svg.find("<g id=\"points\""), end = svg.find("</g>", begin);
  EXPECT_EQ(count(svg.substr(begin, end - begin), "<circle"), 37);
  // The polyline holds the 5 trajectory points.
  const std::smatch m = [&] {
    std::smatch r;
    std::regex_search(svg, r, std::regex("<polyline id=\"trajectory\"[^>]*points=\"([^\"]*)\""));
    return r;
  }();
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(count(m[1].str(), ","), 5);
  EXPECT_EQ(count(svg, "<svg"), 1);
  EXPECT_EQ(count(svg, "<text"), count(svg, "</text>"));
}

TEST(Svg, CategoricalPointsGetALegendAndTheLastCategoryIsBlack) {
  ScatterPlot plot;
  plot.points = Eigen::MatrixXd::Random(6, 2);
  plot.categories = {0, 1, 2, 2, 1, 0};
  plot.category_names = {"open-left", "open-right", "listen"};
  const std::string svg = render_svg(plot);
  EXPECT_NE(svg.find(">listen</text>"), std::string::npos);
  EXPECT_EQ(category_colour(2, 3), "#000000");
  EXPECT_EQ(count(svg, "fill=\"#000000\""), 2 + 1);  // two points and the legend swatch
}

TEST(Svg, MismatchedColoursAreAnError) {
  ScatterPlot plot;
  plot.points = Eigen::MatrixXd::Random(4, 2);
  plot.values = {1, 2};
  EXPECT_THROW(render_svg(plot), std::exception);
}

}  // namespace
}  // namespace metarl

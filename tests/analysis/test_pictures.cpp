// PCA against data whose principal directions are known, and the SVG writer's output.
#include <gtest/gtest.h>

#include <algorithm>
#include <regex>

#include "analysis/pca/pca.h"
#include "analysis/plot/svg_charts.h"
#include "analysis/plot/svg_scatter.h"
#include "analysis/plot/svg_text.h"
#include "core/rng.h"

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

TEST(Svg, CategoricalPointsGetALegendAndNoneIsTheTrajectorysBlack) {
  ScatterPlot plot;
  plot.points = Eigen::MatrixXd::Random(6, 2);
  plot.categories = {0, 1, 2, 2, 1, 0};
  plot.category_names = {"open-left", "open-right", "listen"};
  plot.trajectory = plot.points.topRows(3);
  const std::string svg = render_svg(plot);
  EXPECT_NE(svg.find(">listen</text>"), std::string::npos);
  for (int c = 0; c < 11; ++c) EXPECT_NE(category_colour(c), "#000000") << c;
  EXPECT_NE(category_colour(2), category_colour(1));
  EXPECT_EQ(count(svg, "fill=\"" + category_colour(2) + "\""), 2 + 1);  // two points and the legend swatch
  EXPECT_NE(svg.find("stroke=\"black\""), std::string::npos);           // the trajectory
}

// Every <text> label of an SVG, in order.
std::vector<std::string> labels(const std::string& svg) {
  std::vector<std::string> out;
  const std::regex text("<text[^>]*>([^<]*)</text>");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), text); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1].str());
  return out;
}

TEST(Svg, TicksAreRoundNumbers) {
  const svg::Ticks a = svg::nice_ticks(-50.7, 2370);
  EXPECT_EQ(a.step, 500);
  EXPECT_EQ(a.values.front(), -500);
  EXPECT_EQ(a.values.back(), 2500);
  EXPECT_EQ(svg::tick(1500, a.step), "1500");
  const svg::Ticks b = svg::nice_ticks(0.012, 0.083);
  EXPECT_DOUBLE_EQ(b.step, 0.01);
  EXPECT_EQ(svg::tick(b.values[2], b.step), "0.03");
  const svg::Ticks c = svg::nice_ticks(0, 1.53e8);
  EXPECT_EQ(svg::tick(c.values[1], c.step), "50M");
  EXPECT_EQ(svg::tick(0, c.step), "0");
  EXPECT_EQ(svg::tick(15000, 5000), "15k");
  EXPECT_EQ(svg::tick(-0.0, 0.5), "0.0");
  LineChart chart;
  chart.series.push_back({"run", {0, 1000, 2370}, {-50.7, -3.2, 3.1}, {}, {}});
  for (const std::string& l : labels(render_svg(chart)))
    EXPECT_EQ(l.find("e+"), std::string::npos) << "a tick in exponent notation: " << l;
}

// Long legend names wrap at spaces (one row per line), so two cells that share their first word
// stay apart; a single word too long for a line keeps its two ends.
TEST(Svg, LongLegendNamesWrapInsteadOfLosingTheirMiddle) {
  LineChart chart;
  chart.series.push_back({"predictive (ppo) [ppo_table] (3 seeds)", {0, 1}, {0, 1}, {}, {}});
  chart.series.push_back({"predictive [ppo_table_a2c] (3 seeds)", {0, 1}, {1, 0}, {}, {}});
  chart.series.push_back({"tiger_s08-predictive-seed1-a-long-run", {0, 1}, {1, 1}, {}, {}});
  chart.references.push_back({"Bayes-optimal", 1.0});
  const std::vector<std::string> l = labels(render_svg(chart));
  const std::vector<std::string> want = {"predictive (ppo)", "[ppo_table] (3 seeds)", "predictive",   "[ppo_table_a2c]",
                                         "(3 seeds)",        "tiger_s08-…a-long-run", "Bayes-optimal"};
  ASSERT_GE(l.size(), want.size());
  EXPECT_EQ(std::vector<std::string>(l.end() - static_cast<long>(want.size()), l.end()), want);
}

TEST(Svg, PooledBarsShareTheirSecondLabelAndErrorBarsStopAtZero) {
  BarChart chart;
  chart.groups = {"D_o M→B\nbottleneck", "D_s M→B\nbottleneck", "D_o M→B\nrecurrent", "D_s M→B\nrecurrent"};
  chart.series = {"rl2"};
  chart.value = {{1.0, 0.2, 3.0, 0.5}};
  chart.error = {{0.5, 0.9, 1.0, 2.0}};  // 0.2 - 0.9 and 0.5 - 2 would go below zero
  chart.nonnegative = true;
  const std::string svg = render_svg(chart);
  const std::vector<std::string> l = labels(svg);
  EXPECT_EQ(std::count(l.begin(), l.end(), "bottleneck"), 1);
  EXPECT_EQ(std::count(l.begin(), l.end(), "recurrent"), 1);
  EXPECT_EQ(std::count(l.begin(), l.end(), "D_o M→B"), 2);
  // No tick below zero: the axis starts at 0.
  for (const std::string& t : l)
    if (!t.empty() && (std::isdigit(static_cast<unsigned char>(t[0])) || t[0] == '-')) {
      EXPECT_NE(t[0], '-') << t;
    }
}

TEST(Svg, MismatchedColoursAreAnError) {
  ScatterPlot plot;
  plot.points = Eigen::MatrixXd::Random(4, 2);
  plot.values = {1, 2};
  EXPECT_THROW(render_svg(plot), std::exception);
}

}  // namespace
}  // namespace metarl

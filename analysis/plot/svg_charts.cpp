#include "analysis/plot/svg_charts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "analysis/plot/svg_text.h"
#include "core/error.h"

namespace metarl {
namespace {
using svg::escape;
using svg::fmt;
using svg::tick;
constexpr double kWidth = 680, kHeight = 420, kLeft = 75, kRight = 170, kTop = 40, kBottom = 60;

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  void finish(bool pad) {
    if (!std::isfinite(lo)) lo = 0, hi = 1;
    if (hi - lo < 1e-12) lo -= 0.5, hi += 0.5;
    if (pad) {
      const double p = 0.05 * (hi - lo);
      lo -= p, hi += p;
    }
  }
};

void frame(std::ostringstream& s, const std::string& title, const std::string& x_label, const std::string& y_label) {
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth << "\" height=\"" << kHeight
    << "\" viewBox=\"0 0 " << kWidth << " " << kHeight << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << (kWidth - kRight + kLeft) / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">"
    << escape(title) << "</text>\n"
    << "<rect x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << kWidth - kLeft - kRight << "\" height=\""
    << kHeight - kTop - kBottom << "\" fill=\"none\" stroke=\"#444\"/>\n"
    << "<text x=\"" << fmt((kWidth - kRight + kLeft) / 2) << "\" y=\"" << fmt(kHeight - 16)
    << "\" text-anchor=\"middle\">" << escape(x_label) << "</text>\n"
    << "<text transform=\"translate(18," << fmt(kTop + (kHeight - kTop - kBottom) / 2)
    << ") rotate(-90)\" text-anchor=\"middle\">" << escape(y_label) << "</text>\n";
}

// A legend name wrapped between words into at most kLegendLines lines of about kLegendChars (the
// legend's width), so "predictive (ppo) [ppo_table] (3 seeds)" stays apart from "predictive
// [ppo_table_a2c] (3 seeds)"; a line still too long (a run directory) keeps its two ends.
constexpr size_t kLegendChars = 22, kLegendLines = 3;

std::string keep_ends(const std::string& text) {
  if (text.size() <= kLegendChars) return text;
  return text.substr(0, 10) + "…" + text.substr(text.size() - 10);
}

// The words of a name, a bracketed group ("(3 seeds)") counting as one.
std::vector<std::string> legend_words(const std::string& name) {
  std::vector<std::string> out;
  std::istringstream in(name);
  int depth = 0;
  for (std::string w; in >> w;) {
    if (depth > 0)
      out.back() += " " + w;
    else
      out.push_back(w);
    for (char ch : w) depth = std::max(0, depth + (ch == '(' || ch == '[') - (ch == ')' || ch == ']'));
  }
  return out;
}

std::vector<std::string> legend_lines(const std::string& name) {
  std::vector<std::string> lines;
  for (const std::string& w : legend_words(name)) {
    if (!lines.empty() && (lines.back().size() + 1 + w.size() <= kLegendChars || lines.size() == kLegendLines))
      lines.back() += " " + w;
    else
      lines.push_back(w);
  }
  if (lines.empty()) lines.push_back(name);
  for (std::string& l : lines) l = keep_ends(l);
  return lines;
}

// One legend entry from row `row` on (rows of 18 px); returns the rows it took.
size_t legend_entry(std::ostringstream& s, size_t row, const std::string& colour, const std::string& name,
                    bool dashed) {
  const double y = kTop + 12 + 18 * static_cast<double>(row), x = kWidth - kRight + 12;
  s << "<line x1=\"" << fmt(x) << "\" y1=\"" << fmt(y) << "\" x2=\"" << fmt(x + 22) << "\" y2=\"" << fmt(y)
    << "\" stroke=\"" << colour << "\" stroke-width=\"2.5\"" << (dashed ? " stroke-dasharray=\"5,3\"" : "") << "/>\n";
  const std::vector<std::string> lines = legend_lines(name);
  for (size_t i = 0; i < lines.size(); ++i)
    s << "<text x=\"" << fmt(x + 28) << "\" y=\"" << fmt(y + 4 + 18 * static_cast<double>(i)) << "\">"
      << escape(lines[i]) << "</text>\n";
  return lines.size();
}
template <class Scale>
void y_ticks(std::ostringstream& s, const svg::Ticks& ty, const Scale& sy) {
  for (double fy : ty.values)
    s << "<text x=\"" << fmt(kLeft - 6) << "\" y=\"" << fmt(sy(fy) + 4) << "\" text-anchor=\"end\">"
      << tick(fy, ty.step) << "</text>\n";
}

// Group g's label under its bars. A label may have a second line ("D_o M→B\nbottleneck"):
// consecutive groups sharing it show it once, centred under all of them, so long words do
// not run into each other.
void group_label(std::ostringstream& s, const std::vector<std::string>& groups, size_t g, double gx, double group_w,
                 double y) {
  auto split = [](const std::string& label) {
    const size_t nl = label.find('\n');
    return nl == std::string::npos ? std::make_pair(label, std::string())
                                   : std::make_pair(label.substr(0, nl), label.substr(nl + 1));
  };
  const auto [first, second] = split(groups[g]);
  s << "<text x=\"" << fmt(gx + group_w / 2) << "\" y=\"" << fmt(y) << "\" text-anchor=\"middle\" font-size=\"11\">"
    << escape(first) << "</text>\n";
  if (second.empty() || (g > 0 && split(groups[g - 1]).second == second)) return;
  size_t run = 1;
  while (g + run < groups.size() && split(groups[g + run]).second == second) ++run;
  const double centre = gx + group_w * static_cast<double>(run) / 2;
  s << "<text x=\"" << fmt(centre) << "\" y=\"" << fmt(y + 18) << "\" text-anchor=\"middle\" font-size=\"11\">"
    << escape(second) << "</text>\n";
  if (run > 1)  // a bracket over the run's width
    s << "<line x1=\"" << fmt(gx + 4) << "\" y1=\"" << fmt(y + 5) << "\" x2=\"" << fmt(gx + group_w * run - 4)
      << "\" y2=\"" << fmt(y + 5) << "\" stroke=\"#999\"/>\n";
}
}  // namespace

std::string series_colour(size_t i) {
  static const char* palette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2"};
  return palette[i % (sizeof palette / sizeof *palette)];
}

std::string render_svg(const LineChart& c) {
  Range xr, yr;
  for (const auto& ser : c.series) {
    if (ser.x.size() != ser.mean.size() || (!ser.lo.empty() && ser.lo.size() != ser.x.size()) ||
        (!ser.hi.empty() && ser.hi.size() != ser.x.size()))
      throw Error("line chart '" + c.title + "': series '" + ser.name + "' has columns of different lengths");
    for (size_t i = 0; i < ser.x.size(); ++i) {
      xr.add(ser.x[i]);
      yr.add(ser.mean[i]);
      if (!ser.lo.empty()) yr.add(ser.lo[i]), yr.add(ser.hi[i]);
    }
  }
  for (const auto& r : c.references) yr.add(r.y);
  xr.finish(false);
  yr.finish(true);
  const svg::Ticks tx = svg::nice_ticks(xr.lo, xr.hi), ty = svg::nice_ticks(yr.lo, yr.hi);
  xr.lo = tx.values.front(), xr.hi = tx.values.back(), yr.lo = ty.values.front(), yr.hi = ty.values.back();
  const double pw = kWidth - kLeft - kRight, ph = kHeight - kTop - kBottom;
  auto sx = [&](double x) { return kLeft + (x - xr.lo) / (xr.hi - xr.lo) * pw; };
  auto sy = [&](double y) { return kTop + ph - (y - yr.lo) / (yr.hi - yr.lo) * ph; };
  std::ostringstream s;
  frame(s, c.title, c.x_label, c.y_label);
  for (double fx : tx.values)
    s << "<text x=\"" << fmt(sx(fx)) << "\" y=\"" << fmt(kTop + ph + 16) << "\" text-anchor=\"middle\">"
      << tick(fx, tx.step) << "</text>\n";
  y_ticks(s, ty, sy);
  size_t row = 0;
  for (size_t k = 0; k < c.series.size(); ++k) {
    const LineSeries& ser = c.series[k];
    const std::string colour = series_colour(ser.colour >= 0 ? static_cast<size_t>(ser.colour) : k);
    if (!ser.lo.empty() && !ser.x.empty()) {
      s << "<polygon fill=\"" << colour << "\" fill-opacity=\"0.18\" stroke=\"none\" points=\"";
      for (size_t i = 0; i < ser.x.size(); ++i) s << fmt(sx(ser.x[i])) << "," << fmt(sy(ser.hi[i])) << " ";
      for (size_t i = ser.x.size(); i-- > 0;) s << fmt(sx(ser.x[i])) << "," << fmt(sy(ser.lo[i])) << " ";
      s << "\"/>\n";
    }
    s << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\" points=\"";
    for (size_t i = 0; i < ser.x.size(); ++i) s << fmt(sx(ser.x[i])) << "," << fmt(sy(ser.mean[i])) << " ";
    s << "\"/>\n";
    row += legend_entry(s, row, colour, ser.name, false);
  }
  for (size_t k = 0; k < c.references.size(); ++k) {
    const std::string colour = k == 0 ? "#000000" : "#888888";
    s << "<line x1=\"" << fmt(kLeft) << "\" y1=\"" << fmt(sy(c.references[k].y)) << "\" x2=\"" << fmt(kLeft + pw)
      << "\" y2=\"" << fmt(sy(c.references[k].y)) << "\" stroke=\"" << colour
      << "\" stroke-width=\"1.5\" stroke-dasharray=\"5,3\"/>\n";
    row += legend_entry(s, row, colour, c.references[k].name, true);
  }
  s << "</svg>\n";
  return s.str();
}

std::string render_svg(const BarChart& c) {
  const size_t G = c.groups.size(), S = c.series.size();
  if (c.value.size() != S || c.error.size() != S) throw Error("bar chart '" + c.title + "': one row per series");
  Range yr;
  yr.add(0);
  for (size_t k = 0; k < S; ++k) {
    if (c.value[k].size() != G || c.error[k].size() != G)
      throw Error("bar chart '" + c.title + "': one value per group");
    for (size_t g = 0; g < G; ++g) {
      const double e = std::isfinite(c.error[k][g]) ? c.error[k][g] : 0.0;
      yr.add(c.value[k][g] + e);
      yr.add(c.nonnegative ? std::max(0.0, c.value[k][g] - e) : c.value[k][g] - e);
    }
  }
  yr.finish(true);
  if (c.nonnegative) yr.lo = std::max(yr.lo, 0.0);
  const svg::Ticks ty = svg::nice_ticks(yr.lo, yr.hi);
  yr.lo = ty.values.front(), yr.hi = ty.values.back();
  const double pw = kWidth - kLeft - kRight, ph = kHeight - kTop - kBottom;
  auto sy = [&](double y) { return kTop + ph - (y - yr.lo) / (yr.hi - yr.lo) * ph; };
  const double group_w = pw / static_cast<double>(std::max<size_t>(G, 1)),
               bar_w = 0.8 * group_w / static_cast<double>(std::max<size_t>(S, 1));
  std::ostringstream s;
  frame(s, c.title, "", c.y_label);
  y_ticks(s, ty, sy);
  s << "<line x1=\"" << fmt(kLeft) << "\" y1=\"" << fmt(sy(0)) << "\" x2=\"" << fmt(kLeft + pw) << "\" y2=\""
    << fmt(sy(0)) << "\" stroke=\"#444\"/>\n";
  for (size_t g = 0; g < G; ++g) {
    const double gx = kLeft + group_w * static_cast<double>(g);
    group_label(s, c.groups, g, gx, group_w, kTop + ph + 16);
    for (size_t k = 0; k < S; ++k) {
      const double v = c.value[k][g];
      if (!std::isfinite(v)) continue;
      const double x = gx + 0.1 * group_w + bar_w * static_cast<double>(k);
      s << "<rect x=\"" << fmt(x) << "\" y=\"" << fmt(std::min(sy(v), sy(0))) << "\" width=\"" << fmt(bar_w * 0.92)
        << "\" height=\"" << fmt(std::abs(sy(v) - sy(0))) << "\" fill=\"" << series_colour(k) << "\"/>\n";
      const double e = c.error[k][g], low = c.nonnegative ? std::max(0.0, v - e) : v - e;
      if (std::isfinite(e) && e > 0)
        s << "<line x1=\"" << fmt(x + bar_w * 0.46) << "\" y1=\"" << fmt(sy(low)) << "\" x2=\"" << fmt(x + bar_w * 0.46)
          << "\" y2=\"" << fmt(sy(v + e)) << "\" stroke=\"#000\" stroke-width=\"1.2\"/>\n";
    }
  }
  for (size_t k = 0, row = 0; k < S; ++k) row += legend_entry(s, row, series_colour(k), c.series[k], false);
  s << "</svg>\n";
  return s.str();
}

}  // namespace metarl

#pragma once
// Text helpers shared by the SVG writers: XML escaping and number formats.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace metarl::svg {

inline std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

// A coordinate.
inline std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// Round axis ticks: multiples of a step of 1, 2 or 5 x 10^k, about `target` of them, covering
// [lo, hi]; the axis is then drawn from the first tick to the last.
struct Ticks {
  double step = 1;
  std::vector<double> values;
};

inline Ticks nice_ticks(double lo, double hi, int target = 5) {
  Ticks t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) {
    t.values = {lo};
    return t;
  }
  const double raw = (hi - lo) / target, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / magnitude;
  t.step = (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * magnitude;
  const double first = std::floor(lo / t.step + 1e-9), last = std::ceil(hi / t.step - 1e-9);
  for (double k = first; k <= last + 0.5; ++k) t.values.push_back(k * t.step == 0 ? 0.0 : k * t.step);
  return t;
}

// A tick label with as many decimals as the step needs: 0.05 -> "0.05", 2000 -> "2000",
// 150000000 -> "150M" (k and M past 10^4).
inline std::string tick(double v, double step) {
  char buf[32];
  const double a = std::abs(step);
  if (std::abs(v) <= 1e-9 * a) v = 0.0;  // no "-0"
  if (a >= 1e6 && std::abs(v) >= 1e6) {
    std::snprintf(buf, sizeof buf, "%gM", v / 1e6);
  } else if (a >= 1e3 && std::abs(v) >= 1e4) {
    std::snprintf(buf, sizeof buf, "%gk", v / 1e3);
  } else {
    const int decimals = a > 0 ? std::max(0, static_cast<int>(std::ceil(-std::log10(a) - 1e-9))) : 3;
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

// A value on a colour scale (no step to round to).
inline std::string tick(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace metarl::svg

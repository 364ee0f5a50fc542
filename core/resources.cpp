#include "core/resources.h"

#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/error.h"

namespace metarl {
namespace {

// "12", "12.5G", "300m": a number with an optional unit suffix; throws naming the variable.
double parse_with_suffix(const char* variable, const std::string& text, const std::string& units,
                         const double* factors) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  std::string rest(end);
  while (!rest.empty() && std::isspace(static_cast<unsigned char>(rest.back()))) rest.pop_back();
  double factor = 1;
  if (!rest.empty()) {
    const size_t at = rest.size() == 1 ? units.find(static_cast<char>(std::toupper(rest[0]))) : std::string::npos;
    if (at == std::string::npos)
      throw Error(std::string("environment variable ") + variable + "='" + text +
                  "': expected a positive number with an optional suffix (" + units + ")");
    factor = factors[at];
  }
  if (end == text.c_str() || !std::isfinite(v) || v <= 0)
    throw Error(std::string("environment variable ") + variable + "='" + text + "': expected a positive number");
  return v * factor;
}

}  // namespace

double memory_limit_bytes() {
  if (const char* env = std::getenv("METARL_MEMORY_LIMIT")) {
    static const double factors[] = {1024.0, 1024.0 * 1024, 1024.0 * 1024 * 1024, 1024.0 * 1024 * 1024 * 1024};
    return parse_with_suffix("METARL_MEMORY_LIMIT", env, "KMGT", factors);
  }
  const double physical = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
  double limit = physical > 0 ? physical / 2 : 4e9;
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
    limit = std::min(limit, static_cast<double>(as.rlim_cur));
  return limit;
}

double solve_time_limit_seconds() {
  if (const char* env = std::getenv("METARL_SOLVE_TIME_LIMIT")) {
    static const double factors[] = {1.0, 60.0, 3600.0};
    return parse_with_suffix("METARL_SOLVE_TIME_LIMIT", env, "SMH", factors);
  }
  return 1800.0;
}

std::string format_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  while (bytes >= 1024 && u < 5) bytes /= 1024, ++u;
  char buf[48];
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", bytes, units[u]);
  return buf;
}

std::string format_seconds(double seconds) {
  char buf[48];
  if (seconds < 120)
    std::snprintf(buf, sizeof buf, "%.0f s", seconds);
  else if (seconds < 7200)
    std::snprintf(buf, sizeof buf, "%.0f min", seconds / 60);
  else
    std::snprintf(buf, sizeof buf, "%.1f h", seconds / 3600);
  return buf;
}

void check_resources(const ResourceEstimate& e, const std::string& what) {
  const std::string detail = e.detail.empty() ? "" : " (" + e.detail + ")";
  const double memory = memory_limit_bytes();
  if (e.bytes > memory)
    throw Error(what + " needs about " + format_bytes(e.bytes) + " of memory" + detail + ", more than the limit of " +
                format_bytes(memory) +
                " (half the physical memory, or RLIMIT_AS if lower); choose smaller parameters, or raise the limit "
                "with METARL_MEMORY_LIMIT (e.g. METARL_MEMORY_LIMIT=64G) if the machine has the memory");
  const double time = solve_time_limit_seconds();
  if (e.seconds > time)
    throw Error(what + " would take about " + format_seconds(e.seconds) + detail + ", more than the limit of " +
                format_seconds(time) +
                "; choose smaller parameters, or raise the limit with METARL_SOLVE_TIME_LIMIT "
                "(e.g. METARL_SOLVE_TIME_LIMIT=4h)");
}

Progress::Progress(std::string what, double total, double after, double every)
    : what_(std::move(what)), total_(total), after_(after), every_(every) {
  start_ = last_ = std::chrono::steady_clock::now();
}

void Progress::update(double done) {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < after_ || std::chrono::duration<double>(now - last_).count() < (reported_ ? every_ : 0)) return;
  last_ = now;
  reported_ = true;
  const double fraction = total_ > 0 ? std::min(1.0, done / total_) : 0;
  const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
  spdlog::info("{}: {:.0f}% ({:.0f} of {:.0f}) | {} elapsed | ETA {}", what_, 100 * fraction, done, total_,
               format_seconds(elapsed), format_seconds(eta));
}

}  // namespace metarl

#pragma once
// What a command may use, checked before the work starts: solvers and the trainer estimate
// their memory (and solvers their time) from their parameters and refuse past a limit with
// a message giving the estimate and how to raise the limit, instead of being killed by the
// kernel, throwing std::bad_alloc deep inside, or running for hours without a word.
//   memory: METARL_MEMORY_LIMIT (bytes, or with a K, M, G or T suffix) if set; otherwise half
//           the physical memory, or the process's RLIMIT_AS if that is lower.
//   time:   METARL_SOLVE_TIME_LIMIT (seconds, or with an s, m or h suffix), default 30 minutes,
//           for one Bayes solve (training time is the user's choice: it has an ETA instead).
#include <chrono>
#include <string>

namespace metarl {

struct ResourceEstimate {
  double bytes = 0;    // peak memory of the work, beyond what the process already holds
  double seconds = 0;  // 0: not estimated (short by construction)
  std::string detail;  // what the estimate counts, e.g. "(T+1)^4 = 4.4e8 count states x 16 bytes"
};

double memory_limit_bytes();
double solve_time_limit_seconds();
// Throws Error naming `what`, the estimate, the limit and the variable that raises it.
void check_resources(const ResourceEstimate& estimate, const std::string& what);

std::string format_bytes(double bytes);
std::string format_seconds(double seconds);

// Progress of a long computation (a solve's stages), as training reports it: a line at most
// every `every` seconds with the fraction done and an ETA, and only once the work has run
// for `after` seconds (short solves stay silent). Written through spdlog.
class Progress {
 public:
  Progress(std::string what, double total, double after = 5.0, double every = 10.0);
  void update(double done);

 private:
  std::string what_;
  double total_, after_, every_;
  std::chrono::steady_clock::time_point start_, last_;
  bool reported_ = false;
};

}  // namespace metarl

#pragma once
// Streaming mean / standard error (Welford), used for every reported mean ± sem.
#include <cmath>
#include <cstdint>

namespace metarl {

class RunningStats {
 public:
  void add(double x) {
    ++n_;
    const double d = x - mean_;
    mean_ += d / static_cast<double>(n_);
    m2_ += d * (x - mean_);
  }
  int64_t count() const { return n_; }
  double mean() const { return mean_; }
  double variance() const { return n_ > 1 ? m2_ / static_cast<double>(n_ - 1) : 0.0; }
  double stddev() const { return std::sqrt(variance()); }
  double sem() const { return n_ > 1 ? std::sqrt(variance() / static_cast<double>(n_)) : 0.0; }
  // The exact accumulator, so a resumed run continues an open interval bit for bit.
  double m2() const { return m2_; }
  static RunningStats from_parts(int64_t n, double mean, double m2) {
    RunningStats s;
    s.n_ = n;
    s.mean_ = mean;
    s.m2_ = m2;
    return s;
  }

 private:
  int64_t n_ = 0;
  double mean_ = 0.0, m2_ = 0.0;
};

}  // namespace metarl

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"
#include "envs/common/belief.h"

namespace metarl {

namespace {
double clip01(double p) { return std::clamp(std::isfinite(p) ? p : 0.0, 0.0, 1.0); }
double round_clamped(double v, double lo, double hi) {
  return std::clamp(std::isfinite(v) ? std::round(v) : lo, lo, hi);
}
}  // namespace

Eigen::VectorXd project_belief(const BeliefLayout& layout, const Eigen::VectorXd& mapped,
                               const Eigen::VectorXd& reference) {
  if (mapped.size() != reference.size())
    throw Error("project_belief: mapped size " + std::to_string(mapped.size()) + " != reference size " +
                std::to_string(reference.size()));
  Eigen::VectorXd out = mapped;
  for (const BeliefSegment& seg : layout) {
    if (seg.begin < 0 || seg.begin + seg.size > mapped.size())
      throw Error("project_belief: segment [" + std::to_string(seg.begin) + ", " +
                  std::to_string(seg.begin + seg.size) + ") outside a belief of size " + std::to_string(mapped.size()));
    auto m = out.segment(seg.begin, seg.size);
    const auto ref = reference.segment(seg.begin, seg.size);
    switch (seg.kind) {
      case BeliefSegment::Kind::Probability:
        for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = clip01(m(i));
        break;
      case BeliefSegment::Kind::Simplex: {
        for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = clip01(m(i));
        const double total = m.sum();
        // Nothing left after clipping: no information, so the uniform distribution.
        if (total > 0)
          m /= total;
        else
          m.setConstant(1.0 / static_cast<double>(m.size()));
        break;
      }
      case BeliefSegment::Kind::UniformSubset: {
        // For support size k the nearest is uniform on the k largest entries; try every k.
        std::vector<Eigen::Index> order(static_cast<size_t>(m.size()));
        for (Eigen::Index i = 0; i < m.size(); ++i) order[static_cast<size_t>(i)] = i;
        const Eigen::VectorXd v = m.unaryExpr([](double x) { return std::isfinite(x) ? x : 0.0; });
        std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return v(a) > v(b); });
        const double total_sq = v.squaredNorm();
        double best = std::numeric_limits<double>::infinity(), top_sum = 0;
        Eigen::Index best_k = 1;
        for (Eigen::Index k = 1; k <= v.size(); ++k) {
          top_sum += v(order[static_cast<size_t>(k - 1)]);
          // sum over the support of (v_i - 1/k)^2 plus the rest's v_i^2.
          const double d = total_sq - 2.0 * top_sum / static_cast<double>(k) + 1.0 / static_cast<double>(k);
          if (d < best - 1e-15) best = d, best_k = k;
        }
        m.setZero();
        for (Eigen::Index k = 0; k < best_k; ++k) m(order[static_cast<size_t>(k)]) = 1.0 / static_cast<double>(best_k);
        break;
      }
      case BeliefSegment::Kind::BanditCounts: {
        const Eigen::Index arms = m.size() / 2;
        double pulls_left = 0;
        for (Eigen::Index a = 0; a < arms; ++a) pulls_left += ref(2 * a);
        pulls_left = std::round(pulls_left);
        // Arms in order take their rounded pulls within what is left; the last takes the rest,
        // so the pulls sum to the reference total.
        for (Eigen::Index a = 0; a < arms; ++a) {
          const double pulls = a + 1 == arms ? pulls_left : round_clamped(m(2 * a), 0, pulls_left);
          pulls_left -= pulls;
          m(2 * a) = pulls;
          m(2 * a + 1) = round_clamped(m(2 * a + 1), 0, pulls);
        }
        break;
      }
      case BeliefSegment::Kind::Observed:
        m = ref;
        break;
    }
  }
  return out;
}

}  // namespace metarl

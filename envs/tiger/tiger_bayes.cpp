// Belief filter and Bayes-optimal solvers for Tiger (method §1.3, §1.4, §2).
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/resources.h"
#include "envs/tiger/tiger.h"

namespace metarl {
namespace {
constexpr double kGamma = kPaperDiscount;  // defined once, in env.h
}

double TigerFilter::prob_heard_left(const TigerParams& p, double p_left) {
  return p_left * p.accuracy + (1 - p_left) * (1 - p.accuracy);
}

double TigerFilter::listen_update(const TigerParams& p, double p_left, bool heard_left) {
  const double like_left = heard_left ? p.accuracy : 1 - p.accuracy;
  const double like_right = 1 - like_left;
  const double evidence = p_left * like_left + (1 - p_left) * like_right;
  // At accuracy 1 a belief of certainty makes the other observation impossible: it never occurs
  // (the solvers weight that branch by its probability, 0), and it must not become 0 / 0.
  const double post = evidence > 0 ? p_left * like_left / evidence : p_left;
  return p.stay_prob * post + (1 - p.stay_prob) * (1 - post);
}

void TigerFilter::update(const Action& action, const float* obs, double /*reward*/) {
  // Opening a door ends the episode: nothing to update.
  if (action.index != TigerParams::kListen) return;
  p_left_ = listen_update(params_, p_left_, obs[0] > 0.5F);
}

Eigen::VectorXd TigerFilter::expected_rewards() const {
  Eigen::VectorXd r(3);
  r << p_left_ * TigerParams::kTigerReward + (1 - p_left_) * TigerParams::kTreasureReward,
      p_left_ * TigerParams::kTreasureReward + (1 - p_left_) * TigerParams::kTigerReward, TigerParams::kListenReward;
  return r;
}

// ---- exact finite-horizon alpha vectors ----

std::vector<TigerAlphaSolver::Alpha> TigerAlphaSolver::prune(std::vector<Alpha> lines) {
  // Line value at b: right + (left - right) * b. Upper envelope by slope order.
  std::sort(lines.begin(), lines.end(), [](const Alpha& a, const Alpha& b) {
    const double sa = a.left - a.right, sb = b.left - b.right;
    if (sa != sb) return sa < sb;
    return a.right > b.right;
  });
  std::vector<Alpha> hull;
  auto slope = [](const Alpha& a) { return a.left - a.right; };
  auto cross = [&](const Alpha& a, const Alpha& b) { return (a.right - b.right) / (slope(b) - slope(a)); };
  for (const Alpha& line : lines) {
    if (!hull.empty() && std::abs(slope(hull.back()) - slope(line)) < 1e-12) continue;  // same slope, lower
    while (hull.size() >= 2 && cross(hull[hull.size() - 2], line) <= cross(hull[hull.size() - 2], hull.back()))
      hull.pop_back();
    hull.push_back(line);
  }
  // Keep the lines whose interval of dominance meets [0, 1] in more than a sliver: a line
  // that is best only on an interval shorter than 1e-9 changes the value by < 1e-7.
  std::vector<Alpha> out;
  for (size_t i = 0; i < hull.size(); ++i) {
    const double lo = std::max(0.0, i == 0 ? -INFINITY : cross(hull[i - 1], hull[i]));
    const double hi = std::min(1.0, i + 1 == hull.size() ? INFINITY : cross(hull[i], hull[i + 1]));
    if (hi - lo > 1e-9) out.push_back(hull[i]);
  }
  return out;  // ordered by slope: left to right along b
}

namespace {
// Upper envelope of the pointwise sum of two envelopes (each ordered left to right along b):
// on every interval between the merged breakpoints the sum is one line, so the cross-sum
// needs |a| + |b| lines rather than |a| * |b|.
std::vector<TigerAlphaSolver::Alpha> envelope_sum(const std::vector<TigerAlphaSolver::Alpha>& a,
                                                  const std::vector<TigerAlphaSolver::Alpha>& b) {
  using Alpha = TigerAlphaSolver::Alpha;
  auto breakpoint = [](const std::vector<Alpha>& v, size_t i) {  // right end of line i's interval
    if (i + 1 >= v.size()) return static_cast<double>(INFINITY);
    const Alpha &l = v[i], &r = v[i + 1];
    return (l.right - r.right) / ((r.left - r.right) - (l.left - l.right));
  };
  std::vector<Alpha> out;
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    out.push_back({a[i].left + b[j].left, a[i].right + b[j].right, -1});
    const double bi = breakpoint(a, i), bj = breakpoint(b, j);
    if (bi <= bj) ++i;
    if (bj <= bi) ++j;
  }
  return out;
}
}  // namespace

void TigerAlphaSolver::solve() {
  const TigerParams& p = params_;
  stages_.assign(p.horizon + 1, {});
  std::vector<Alpha> next = {{0.0, 0.0, -1}};  // steps-to-go 0: nothing more to earn
  size_t held = 0;
  Progress progress("solving Tiger's alpha vectors", p.horizon);
  const double s = p.stay_prob;
  for (int k = 1; k <= p.horizon; ++k) {
    // g_{o,alpha}(s) = P(o | s) * sum_s' T(s, s') alpha(s'): observation first, then the move.
    std::vector<Alpha> heard_left, heard_right;
    for (const Alpha& a : next) {
      const double moved_l = s * a.left + (1 - s) * a.right;
      const double moved_r = s * a.right + (1 - s) * a.left;
      heard_left.push_back({p.accuracy * moved_l, (1 - p.accuracy) * moved_r, a.action});
      heard_right.push_back({(1 - p.accuracy) * moved_l, p.accuracy * moved_r, a.action});
    }
    heard_left = prune(heard_left);
    heard_right = prune(heard_right);
    std::vector<Alpha> candidates = {
        {TigerParams::kTigerReward, TigerParams::kTreasureReward, TigerParams::kOpenLeft},
        {TigerParams::kTreasureReward, TigerParams::kTigerReward, TigerParams::kOpenRight}};
    for (const Alpha& g : envelope_sum(heard_left, heard_right))
      candidates.push_back({TigerParams::kListenReward + kGamma * g.left, TigerParams::kListenReward + kGamma * g.right,
                            TigerParams::kListen});
    stages_[k] = prune(candidates);
    next = stages_[k];
    // How many lines survive pruning shows only while solving: the limit is checked as it grows.
    held += stages_[k].size() * sizeof(Alpha);
    check_resources({static_cast<double>(held + 4 * candidates.size() * sizeof(Alpha)), 0,
                     std::to_string(k) + " of " + std::to_string(p.horizon) + " stages solved, " +
                         std::to_string(stages_[k].size()) + " alpha vectors in the last"},
                    "the finite_horizon_alpha solve");
    progress.update(k);
  }
}

const TigerAlphaSolver::Alpha& TigerAlphaSolver::best(double p_left, int steps_to_go) const {
  if (stages_.empty()) throw Error("TigerAlphaSolver: solve() was not called");
  const int k = std::clamp(steps_to_go, 1, params_.horizon);
  const auto& stage = stages_[k];
  // The stage is an upper envelope ordered along b, so line values at a fixed b rise and
  // then fall with the index: binary search for the peak.
  size_t lo = 0, hi = stage.size() - 1;
  while (lo < hi) {
    const size_t mid = (lo + hi) / 2;
    if (stage[mid].at(p_left) < stage[mid + 1].at(p_left))
      lo = mid + 1;
    else
      hi = mid;
  }
  return stage[lo];
}

double TigerAlphaSolver::value(double p_left, int steps_to_go) const {
  if (steps_to_go <= 0) return 0.0;
  return best(p_left, steps_to_go).at(p_left);
}

int TigerAlphaSolver::act(const Eigen::VectorXd& belief, int steps_to_go) const {
  return best(belief(0), steps_to_go).action;
}

nlohmann::json TigerAlphaSolver::info() const {
  size_t most = 0;
  for (const auto& s : stages_) most = std::max(most, s.size());
  return {{"horizon", params_.horizon}, {"max_alpha_vectors", most}};
}

// ---- stationary grid value iteration ----

double TigerGridSolver::interpolate(double b) const {
  const double x = std::clamp(b, 0.0, 1.0) * (grid_ - 1);
  const int i = std::min(static_cast<int>(x), grid_ - 2);
  const double f = x - i;
  return (1 - f) * v_(i) + f * v_(i + 1);
}

Eigen::Vector3d TigerGridSolver::q_values(double b) const {
  const double hl = TigerFilter::prob_heard_left(params_, b);
  const double listen =
      TigerParams::kListenReward + kGamma * (hl * interpolate(TigerFilter::listen_update(params_, b, true)) +
                                             (1 - hl) * interpolate(TigerFilter::listen_update(params_, b, false)));
  Eigen::Vector3d q;
  q << b * TigerParams::kTigerReward + (1 - b) * TigerParams::kTreasureReward,
      b * TigerParams::kTreasureReward + (1 - b) * TigerParams::kTigerReward, listen;
  return q;
}

void TigerGridSolver::solve() {
  v_ = Eigen::VectorXd::Zero(grid_);
  Eigen::VectorXd next(grid_);
  iterations_ = 0;
  residual_ = INFINITY;
  while (iterations_ < max_iterations_ && residual_ > tol_) {
    for (int i = 0; i < grid_; ++i) next(i) = q_values(static_cast<double>(i) / (grid_ - 1)).maxCoeff();
    residual_ = (next - v_).cwiseAbs().maxCoeff();
    v_.swap(next);
    ++iterations_;
  }
}

int TigerGridSolver::act(const Eigen::VectorXd& belief, int /*steps_to_go*/) const {
  if (v_.size() == 0) throw Error("TigerGridSolver: solve() was not called");
  Eigen::Index a = 0;
  q_values(belief(0)).maxCoeff(&a);
  return static_cast<int>(a);
}

nlohmann::json TigerGridSolver::info() const {
  return {{"grid", grid_}, {"iterations", iterations_}, {"residual", residual_}, {"tolerance", tol_}};
}

}  // namespace metarl

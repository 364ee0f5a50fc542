#include "envs/pomdp/pomdp_solvers.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"
#include "core/resources.h"
#include "envs/pomdp/simplex_lp.h"

namespace metarl {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

SignalModel base_model(const PomdpModel& m) {
  SignalModel out;
  out.num_states = m.num_states();
  out.num_actions = m.num_actions();
  out.discount = m.discount;
  out.reward = m.expected_reward();
  out.start = m.start;
  return out;
}

void index_signals(SignalModel* out) {
  out->signals.assign(out->num_actions, {});
  for (int a = 0; a < out->num_actions; ++a)
    for (int z = 0; z < out->num_signals; ++z)
      if (out->kernel[a][z].cwiseAbs().maxCoeff() > 0.0) out->signals[a].push_back(z);
}

}  // namespace

bool same_reward(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }

double SignalModel::update(const Eigen::VectorXd& belief, int action, int signal, Eigen::VectorXd* posterior) const {
  Eigen::VectorXd next = kernel[action][signal].transpose() * belief;
  const double p = next.sum();
  if (p > 0.0 && posterior) *posterior = next / p;
  return p;
}

int SignalModel::find_signal(int observation, double reward) const {
  for (int z = 0; z < num_signals; ++z)
    if (signal_observation[z] == observation && same_reward(signal_reward[z], reward)) return z;
  return -1;
}

namespace {
// The kernels are A x Z dense S x S matrices: checked before they are allocated.
void check_kernel_memory(const PomdpModel& m, int signals) {
  const double S = m.num_states();
  check_resources({8.0 * m.num_actions() * signals * S * S, 0,
                   std::to_string(m.num_actions()) + " actions x " + std::to_string(signals) + " signals x " +
                       std::to_string(m.num_states()) + "^2 states"},
                  "the signal model of " + m.file);
}
}  // namespace

SignalModel observation_signal_model(const PomdpModel& m) {
  SignalModel out = base_model(m);
  const int S = m.num_states(), O = m.num_observations();
  out.num_signals = O;
  check_kernel_memory(m, O);
  out.kernel.assign(out.num_actions, std::vector<Eigen::MatrixXd>(O, Eigen::MatrixXd::Zero(S, S)));
  for (int a = 0; a < out.num_actions; ++a)
    for (int o = 0; o < O; ++o) out.kernel[a][o] = m.transition[a] * m.observation[a].col(o).asDiagonal();
  index_signals(&out);
  return out;
}

SignalModel observation_reward_signal_model(const PomdpModel& m) {
  SignalModel out = base_model(m);
  const int S = m.num_states(), A = m.num_actions(), O = m.num_observations();
  // Every (o, r) that some (s, a, s') produces with positive probability is a signal.
  for (int a = 0; a < A; ++a)
    for (int s = 0; s < S; ++s)
      for (int t = 0; t < S; ++t) {
        if (m.transition[a](s, t) <= 0.0) continue;
        for (int o = 0; o < O; ++o) {
          if (m.observation[a](t, o) <= 0.0) continue;
          const double r = m.reward[a][s](t, o);
          bool known = false;
          for (size_t z = 0; z < out.signal_observation.size() && !known; ++z)
            known = out.signal_observation[z] == o && same_reward(out.signal_reward[z], r);
          if (!known) {
            if (out.signal_observation.size() >= kPomdpMaxSignals)
              throw Error(m.file + ": more than " + std::to_string(kPomdpMaxSignals) +
                          " distinct (observation, reward) pairs: the rewards must take few values for the "
                          "agent's POMDP (it sees its rewards)");
            out.signal_observation.push_back(o);
            out.signal_reward.push_back(r);
          }
        }
      }
  out.num_signals = static_cast<int>(out.signal_observation.size());
  check_kernel_memory(m, out.num_signals);
  out.kernel.assign(A, std::vector<Eigen::MatrixXd>(out.num_signals, Eigen::MatrixXd::Zero(S, S)));
  for (int a = 0; a < A; ++a)
    for (int s = 0; s < S; ++s)
      for (int t = 0; t < S; ++t)
        for (int o = 0; o < O; ++o) {
          const double p = m.transition[a](s, t) * m.observation[a](t, o);
          if (p <= 0.0) continue;
          out.kernel[a][out.find_signal(o, m.reward[a][s](t, o))](s, t) += p;
        }
  index_signals(&out);
  return out;
}

int best_alpha(const std::vector<AlphaVector>& vectors, const Eigen::VectorXd& belief) {
  int best = -1;
  double best_value = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < vectors.size(); ++i) {
    const double v = vectors[i].values.dot(belief);
    if (v > best_value) {
      best_value = v;
      best = static_cast<int>(i);
    }
  }
  return best;
}

namespace {}  // namespace

// The largest margin by which `alpha` beats every vector of `kept` at some belief, and that
// belief (Lark's LP). b_{S-1} = 1 - sum of the others; delta shifted by `shift` to be >= 0.
double alpha_witness(const Eigen::VectorXd& alpha, const std::vector<AlphaVector>& kept, Eigen::VectorXd* witness) {
  const int S = static_cast<int>(alpha.size());
  const int m = static_cast<int>(kept.size());
  if (S == 1) {
    double margin = std::numeric_limits<double>::infinity();
    for (const auto& w : kept) margin = std::min(margin, alpha(0) - w.values(0));
    *witness = Eigen::VectorXd::Ones(1);
    return margin;
  }
  double shift = 1.0;
  for (const auto& w : kept) shift = std::max(shift, 1.0 - (alpha(S - 1) - w.values(S - 1)));
  Eigen::MatrixXd A(m + 1, S);
  Eigen::VectorXd rhs(m + 1);
  for (int k = 0; k < m; ++k) {
    const Eigen::VectorXd d = alpha - kept[k].values;
    A.block(k, 0, 1, S - 1) = -(d.head(S - 1).array() - d(S - 1)).matrix().transpose();
    A(k, S - 1) = 1.0;
    rhs(k) = d(S - 1) + shift;
  }
  A.row(m).setZero();
  A.block(m, 0, 1, S - 1).setOnes();
  rhs(m) = 1.0;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(S);
  c(S - 1) = 1.0;
  const LpResult lp = maximize_lp(c, A, rhs);
  if (lp.status != LpResult::Status::Optimal) return -std::numeric_limits<double>::infinity();
  Eigen::VectorXd b(S);
  b.head(S - 1) = lp.x.head(S - 1).cwiseMax(0.0);
  b(S - 1) = std::max(0.0, 1.0 - b.head(S - 1).sum());
  *witness = b / b.sum();
  return lp.value - shift;
}

namespace {

bool lexicographically_greater(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (a(i) > b(i)) return true;
    if (a(i) < b(i)) return false;
  }
  return false;
}

// The best vector at `b`, ties broken lexicographically (so the pick is never a vector that
// only touches the envelope).
size_t best_with_ties(const std::vector<AlphaVector>& vs, const Eigen::VectorXd& b) {
  size_t best = 0;
  double best_value = vs[0].values.dot(b);
  for (size_t i = 1; i < vs.size(); ++i) {
    const double v = vs[i].values.dot(b);
    if (v > best_value + 1e-12 ||
        (v >= best_value - 1e-12 && lexicographically_greater(vs[i].values, vs[best].values))) {
      best = i;
      best_value = std::max(best_value, v);
    }
  }
  return best;
}

std::vector<AlphaVector> remove_pointwise_dominated(std::vector<AlphaVector> vs) {
  std::vector<char> keep(vs.size(), 1);
  for (size_t i = 0; i < vs.size(); ++i)
    for (size_t j = 0; j < vs.size() && keep[i]; ++j) {
      if (i == j || !keep[j]) continue;
      const bool geq = (vs[j].values.array() >= vs[i].values.array()).all();
      // Equal vectors: keep the first copy only.
      if (geq && ((vs[j].values.array() > vs[i].values.array()).any() || j < i)) keep[i] = 0;
    }
  std::vector<AlphaVector> out;
  for (size_t i = 0; i < vs.size(); ++i)
    if (keep[i]) out.push_back(std::move(vs[i]));
  return out;
}

}  // namespace

std::vector<AlphaVector> prune_alpha_vectors(std::vector<AlphaVector> vectors, double tolerance) {
  std::vector<AlphaVector> frontier = remove_pointwise_dominated(std::move(vectors));
  if (frontier.size() <= 1) return frontier;
  const int S = static_cast<int>(frontier[0].values.size());
  std::vector<AlphaVector> kept;
  auto take = [&](size_t i) {
    kept.push_back(std::move(frontier[i]));
    frontier.erase(frontier.begin() + static_cast<std::ptrdiff_t>(i));
  };
  for (int s = 0; s < S && !frontier.empty(); ++s) take(best_with_ties(frontier, Eigen::VectorXd::Unit(S, s)));
  while (!frontier.empty()) {
    Eigen::VectorXd witness;
    const double scale = std::max(1.0, frontier.back().values.cwiseAbs().maxCoeff());
    const double margin = alpha_witness(frontier.back().values, kept, &witness);
    if (margin > tolerance * scale) {
      take(best_with_ties(frontier, witness));
    } else {
      frontier.pop_back();
    }
  }
  return kept;
}

ExactViResult exact_value_iteration(const SignalModel& model, int horizon, const ExactViLimits& limits) {
  const auto start = Clock::now();
  ExactViResult out;
  const int S = model.num_states;
  out.stages.push_back({AlphaVector{Eigen::VectorXd::Zero(S), 0}});
  auto over = [&](size_t size, int k) {
    out.seconds = seconds_since(start);
    if (size > static_cast<size_t>(limits.max_vectors)) {
      out.reason =
          "more than " + std::to_string(limits.max_vectors) + " vectors at " + std::to_string(k) + " steps to go";
      return true;
    }
    if (seconds_since(start) > limits.max_seconds) {
      char seconds[32];
      std::snprintf(seconds, sizeof seconds, "%g", limits.max_seconds);
      out.reason = std::string("more than ") + seconds + " s by " + std::to_string(k) + " steps to go";
      return true;
    }
    return false;
  };
  for (int k = 1; k <= horizon; ++k) {
    const auto& previous = out.stages.back();
    std::vector<AlphaVector> all;
    for (int a = 0; a < model.num_actions; ++a) {
      const auto& zs = model.signals[a];
      const Eigen::VectorXd share = model.reward.col(a) / static_cast<double>(zs.size());
      std::vector<AlphaVector> acc;
      for (size_t zi = 0; zi < zs.size(); ++zi) {
        std::vector<AlphaVector> projected;
        for (const auto& alpha : previous)
          projected.push_back({share + model.discount * model.kernel[a][zs[zi]] * alpha.values, a});
        projected = prune_alpha_vectors(std::move(projected));
        if (zi == 0) {
          acc = std::move(projected);
          continue;
        }
        if (static_cast<long>(acc.size() * projected.size()) > limits.max_cross_sum) {
          out.reason = "a cross-sum of more than " + std::to_string(limits.max_cross_sum) + " vectors at " +
                       std::to_string(k) + " steps to go";
          out.seconds = seconds_since(start);
          return out;
        }
        std::vector<AlphaVector> sum;
        sum.reserve(acc.size() * projected.size());
        for (const auto& x : acc)
          for (const auto& y : projected) sum.push_back({x.values + y.values, a});
        acc = prune_alpha_vectors(std::move(sum));
        if (over(acc.size(), k)) return out;
      }
      all.insert(all.end(), acc.begin(), acc.end());
    }
    out.stages.push_back(prune_alpha_vectors(std::move(all)));
    if (over(out.stages.back().size(), k)) return out;
  }
  out.feasible = true;
  out.seconds = seconds_since(start);
  return out;
}

Hsvi::Hsvi(const SignalModel& model, HsviSettings settings) : model_(model), settings_(settings) {
  const int S = model.num_states, A = model.num_actions;
  const double g = model.discount;
  // T_a = sum over signals of the kernels.
  std::vector<Eigen::MatrixXd> transition(A, Eigen::MatrixXd::Zero(S, S));
  for (int a = 0; a < A; ++a)
    for (int z : model.signals[a]) transition[a] += model.kernel[a][z];
  auto fib_backup = [&](const Eigen::MatrixXd& q) {
    Eigen::MatrixXd next = model.reward;
    for (int a = 0; a < A; ++a)
      for (int z : model.signals[a]) next.col(a) += g * (model.kernel[a][z] * q).rowwise().maxCoeff();
    return next;
  };
  if (settings_.horizon > 0) {
    const int T = settings_.horizon;
    lower_.assign(T + 1, {});
    fib_.assign(T + 1, Eigen::MatrixXd::Zero(S, A));
    upper_points_.assign(T + 1, {});
    lower_[0].push_back({Eigen::VectorXd::Zero(S), 0});
    std::vector<Eigen::VectorXd> blind(A, Eigen::VectorXd::Zero(S));
    for (int k = 1; k <= T; ++k) {
      for (int a = 0; a < A; ++a) {
        blind[a] = model.reward.col(a) + g * transition[a] * blind[a];
        lower_[k].push_back({blind[a], a});
      }
      fib_[k] = fib_backup(fib_[k - 1]);
    }
  } else {
    if (g >= 1.0) throw Error("the infinite-horizon solver needs a discount below 1 (the file declares 1)");
    lower_.assign(1, {});
    upper_points_.assign(1, {});
    for (int a = 0; a < A; ++a) {
      const Eigen::MatrixXd system = Eigen::MatrixXd::Identity(S, S) - g * transition[a];
      lower_[0].push_back({system.partialPivLu().solve(model.reward.col(a)), a});
    }
    // The FIB iteration from an upper bound stays above its fixed point, hence above V*.
    Eigen::MatrixXd q = Eigen::MatrixXd::Constant(S, A, model.reward.maxCoeff() / (1.0 - g));
    for (int it = 0; it < 100000; ++it) {
      Eigen::MatrixXd next = fib_backup(q);
      const double change = (next - q).cwiseAbs().maxCoeff();
      q = std::move(next);
      if (change < 1e-11) break;
    }
    fib_.assign(1, q);
  }
  for (const auto& q : fib_) corner_.push_back(q.rowwise().maxCoeff());
  for (const auto& set : lower_) lower_kept_.push_back(set.size());
}

int Hsvi::stage(int steps_to_go) const {
  if (settings_.horizon <= 0) return 0;
  return std::clamp(steps_to_go, 0, settings_.horizon);
}
int Hsvi::next_stage(int st) const { return settings_.horizon > 0 ? st - 1 : 0; }

double Hsvi::stage_lower(const Eigen::VectorXd& b, int st) const {
  const auto& vs = lower_[st];
  return vs[best_alpha(vs, b)].values.dot(b);
}

double Hsvi::stage_upper(const Eigen::VectorXd& b, int st) const {
  const double fib = (b.transpose() * fib_[st]).maxCoeff();
  const double corner = corner_[st].dot(b);
  double saw = corner;
  for (const Point& p : upper_points_[st]) {
    double ratio = std::numeric_limits<double>::infinity();
    for (Eigen::Index s = 0; s < b.size(); ++s)
      if (p.belief(s) > 0.0) ratio = std::min(ratio, b(s) / p.belief(s));
    saw = std::min(saw, corner + ratio * (p.value - corner_[st].dot(p.belief)));
  }
  return std::min(fib, saw);
}

double Hsvi::lower(const Eigen::VectorXd& b, int steps_to_go) const { return stage_lower(b, stage(steps_to_go)); }
double Hsvi::upper(const Eigen::VectorXd& b, int steps_to_go) const { return stage_upper(b, stage(steps_to_go)); }

int Hsvi::act(const Eigen::VectorXd& b, int steps_to_go) const {
  const auto& vs = lower_[stage(steps_to_go)];
  return vs[best_alpha(vs, b)].action;
}

void Hsvi::backup(const Eigen::VectorXd& b, int st) {
  const int nst = next_stage(st);
  const double g = model_.discount;
  const int S = model_.num_states;
  AlphaVector best_vector;
  double best_lower = -std::numeric_limits<double>::infinity();
  double best_upper = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < model_.num_actions; ++a) {
    Eigen::VectorXd alpha = model_.reward.col(a);
    double q_upper = b.dot(model_.reward.col(a));
    for (int z : model_.signals[a]) {
      const Eigen::MatrixXd& kernel = model_.kernel[a][z];
      Eigen::VectorXd next = kernel.transpose() * b;
      const double p = next.sum();
      // A signal impossible at b still needs a continuation for the vector to be valid
      // elsewhere: take the one best for the signal's unnormalized image of the uniform belief.
      const Eigen::VectorXd probe =
          p > 1e-300 ? Eigen::VectorXd(next / p) : Eigen::VectorXd(kernel.transpose() * Eigen::VectorXd::Ones(S));
      const auto& next_set = lower_[nst];
      alpha += g * kernel * next_set[best_alpha(next_set, probe)].values;
      if (p > 1e-300) q_upper += g * p * stage_upper(probe, nst);
    }
    const double value = alpha.dot(b);
    if (value > best_lower) {
      best_lower = value;
      best_vector = {alpha, a};
    }
    best_upper = std::max(best_upper, q_upper);
  }
  if (best_lower > stage_lower(b, st) + 1e-12) {
    lower_[st].push_back(std::move(best_vector));
    // Keep the set small: drop pointwise-dominated vectors when it has doubled.
    if (lower_[st].size() >= 2 * lower_kept_[st] + 8) {
      lower_[st] = remove_pointwise_dominated(std::move(lower_[st]));
      lower_kept_[st] = lower_[st].size();
    }
  }
  if (best_upper < stage_upper(b, st) - 1e-12) {
    Eigen::Index top = 0;
    if (b.maxCoeff(&top) > 1.0 - 1e-12) {
      corner_[st](top) = std::min(corner_[st](top), best_upper);
    } else {
      upper_points_[st].push_back({b, best_upper});
    }
  }
}

double Hsvi::gap_target(double lower_value) const {
  return settings_.relative_gap * std::max(1.0, std::abs(lower_value));
}

void Hsvi::explore(const Eigen::VectorXd& b, int st, int depth, double epsilon) {
  const bool finite = settings_.horizon > 0;
  if (finite && st == 0) return;
  const double threshold = finite ? epsilon : epsilon * std::pow(model_.discount, -depth);
  if (stage_upper(b, st) - stage_lower(b, st) <= threshold || depth >= settings_.max_depth) return;
  const int nst = next_stage(st);
  // The action with the best upper bound, then the signal with the largest weighted excess gap.
  int best_action = 0;
  double best_q = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < model_.num_actions; ++a) {
    double q = b.dot(model_.reward.col(a));
    for (int z : model_.signals[a]) {
      Eigen::VectorXd next;
      const double p = model_.update(b, a, z, &next);
      if (p > 1e-300) q += model_.discount * p * stage_upper(next, nst);
    }
    if (q > best_q) {
      best_q = q;
      best_action = a;
    }
  }
  const double next_threshold = finite ? epsilon : epsilon * std::pow(model_.discount, -(depth + 1));
  double best_excess = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_next;
  for (int z : model_.signals[best_action]) {
    Eigen::VectorXd next;
    const double p = model_.update(b, best_action, z, &next);
    if (p <= 1e-300) continue;
    const double excess = p * (stage_upper(next, nst) - stage_lower(next, nst) - next_threshold);
    if (excess > best_excess) {
      best_excess = excess;
      best_next = next;
    }
  }
  if (best_next.size() > 0 && best_excess > 0) explore(best_next, nst, depth + 1, epsilon);
  backup(b, st);
}

void Hsvi::solve(const Eigen::VectorXd& b0) {
  const auto start = Clock::now();
  const int root = settings_.horizon > 0 ? settings_.horizon : 0;
  while (true) {
    const double lo = stage_lower(b0, root), hi = stage_upper(b0, root);
    if (hi - lo <= gap_target(lo)) {
      converged_ = true;
      break;
    }
    if (seconds_since(start) > settings_.max_seconds) break;
    explore(b0, root, 0, gap_target(lo));
    ++trials_;
  }
  seconds_ = seconds_since(start);
}

}  // namespace metarl

#include "envs/dynbandit/dynbandit.h"

#include <algorithm>

#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {
constexpr double kGamma = kPaperDiscount;  // defined once, in env.h
}

DynBanditTask::DynBanditTask(DynBanditParams params) : params_(params) {
  spec_.name = "dynamic_bandit";
  spec_.id = task_string(to_json());
  spec_.obs_dim = 0;
  spec_.action.discrete = true;
  spec_.action.n = 2;
  spec_.horizon = params.horizon;
  spec_.reward_min = 0.0;
  spec_.reward_max = 1.0;
  spec_.reward_likelihood = Likelihood::Bernoulli;
  spec_.reward_values = {0.0, 1.0};
  spec_.action_names = {"arm-1", "arm-2"};
}

nlohmann::json DynBanditTask::to_json() const {
  const auto& p = params_;
  return {{"name", "dynamic_bandit"}, {"p1_s0", p.p[0][0]}, {"p1_s1", p.p[0][1]}, {"p2_s0", p.p[1][0]},
          {"p2_s1", p.p[1][1]},       {"stay1", p.stay[0]}, {"stay2", p.stay[1]}, {"horizon", p.horizon}};
}

std::unique_ptr<Env> DynBanditTask::make_env() const { return std::make_unique<DynBanditEnv>(spec_, params_); }

std::vector<std::unique_ptr<BayesSolver>> DynBanditTask::make_solvers() const {
  std::vector<std::unique_ptr<BayesSolver>> out;
  out.push_back(std::make_unique<DynBanditGridSolver>(params_));
  return out;
}

void DynBanditEnv::reset(Rng& rng, float* /*obs*/) {
  state_[0] = rng.bernoulli(0.5) ? 1 : 0;
  state_[1] = rng.bernoulli(0.5) ? 1 : 0;
  t_ = 0;
}

StepResult DynBanditEnv::step(const Action& action, Rng& rng, float* /*obs*/) {
  StepResult r;
  ++t_;
  const int a = action.index;
  r.reward = rng.bernoulli(params_.p[a][state_[a]]) ? 1.0 : 0.0;
  for (int k = 0; k < 2; ++k)
    if (!rng.bernoulli(params_.stay[k])) state_[k] = 1 - state_[k];
  r.terminated = t_ >= params_.horizon;  // the horizon is part of the task (method §3.4)
  return r;
}

Eigen::VectorXd DynBanditEnv::hidden_state() const {
  Eigen::VectorXd h(2);
  h << state_[0], state_[1];
  return h;
}

Eigen::VectorXd DynBanditEnv::expected_rewards() const {
  Eigen::VectorXd r(2);
  r << params_.p[0][state_[0]], params_.p[1][state_[1]];
  return r;
}

// ---- belief ----

double DynBanditFilter::prob_reward(const DynBanditParams& p, const Eigen::Vector2d& b, int arm) {
  return b(arm) * p.p[arm][0] + (1 - b(arm)) * p.p[arm][1];
}

Eigen::Vector2d DynBanditFilter::next(const DynBanditParams& p, const Eigen::Vector2d& b, int arm, bool rewarded) {
  Eigen::Vector2d post = b;
  const double l0 = rewarded ? p.p[arm][0] : 1 - p.p[arm][0];
  const double l1 = rewarded ? p.p[arm][1] : 1 - p.p[arm][1];
  const double z = b(arm) * l0 + (1 - b(arm)) * l1;
  post(arm) = z > 0 ? b(arm) * l0 / z : b(arm);
  for (int k = 0; k < 2; ++k) post(k) = post(k) * p.stay[k] + (1 - post(k)) * (1 - p.stay[k]);
  return post;
}

void DynBanditFilter::update(const Action& action, const float* /*obs*/, double reward) {
  b_ = next(params_, b_, action.index, reward > 0.5);
}

Eigen::VectorXd DynBanditFilter::expected_rewards() const {
  Eigen::VectorXd r(2);
  r << prob_reward(params_, b_, 0), prob_reward(params_, b_, 1);
  return r;
}

// ---- finite-horizon grid value iteration ----

double DynBanditGridSolver::interpolate(const std::vector<double>& v, const Eigen::Vector2d& b) const {
  const double x = std::clamp(b(0), 0.0, 1.0) * (grid_ - 1), y = std::clamp(b(1), 0.0, 1.0) * (grid_ - 1);
  const int i = std::min(static_cast<int>(x), grid_ - 2), j = std::min(static_cast<int>(y), grid_ - 2);
  const double fx = x - i, fy = y - j;
  const auto at = [&](int a, int c) { return v[static_cast<size_t>(a) * grid_ + c]; };
  return (1 - fx) * ((1 - fy) * at(i, j) + fy * at(i, j + 1)) + fx * ((1 - fy) * at(i + 1, j) + fy * at(i + 1, j + 1));
}

double DynBanditGridSolver::q(const Eigen::Vector2d& b, int arm, int steps_to_go) const {
  const double pr = DynBanditFilter::prob_reward(params_, b, arm);
  if (steps_to_go <= 1) return pr;
  const auto& v = v_[steps_to_go - 1];
  return pr * (1 + kGamma * interpolate(v, DynBanditFilter::next(params_, b, arm, true))) +
         (1 - pr) * kGamma * interpolate(v, DynBanditFilter::next(params_, b, arm, false));
}

// A grid x grid table of doubles per stage, kept for acting; measured 1.1e-8 s a cell-stage.
ResourceEstimate DynBanditGridSolver::estimate() const {
  const double cells = static_cast<double>(grid_) * grid_, stages = params_.horizon + 1.0;
  return {8 * cells * stages + 208 * cells, 1.1e-8 * cells * stages,
          std::to_string(params_.horizon) + " stages x " + std::to_string(grid_) + "^2 grid values"};
}

void DynBanditGridSolver::solve() {
  if (grid_ < 2) throw Error("dynamic bandit solver: grid must be >= 2");
  const int T = params_.horizon;
  const size_t cells = static_cast<size_t>(grid_) * grid_;
  // Successor beliefs of every grid point do not depend on the stage: precompute the
  // bilinear corners and weights once.
  struct Succ {
    double pr;
    int idx[2][4];
    double w[2][4];
  };
  std::vector<Succ> succ(cells * 2);
  for (int i = 0; i < grid_; ++i)
    for (int j = 0; j < grid_; ++j) {
      const Eigen::Vector2d b(static_cast<double>(i) / (grid_ - 1), static_cast<double>(j) / (grid_ - 1));
      for (int arm = 0; arm < 2; ++arm) {
        Succ& s = succ[(static_cast<size_t>(i) * grid_ + j) * 2 + arm];
        s.pr = DynBanditFilter::prob_reward(params_, b, arm);
        for (int r = 0; r < 2; ++r) {
          const Eigen::Vector2d n = DynBanditFilter::next(params_, b, arm, r == 1);
          const double x = std::clamp(n(0), 0.0, 1.0) * (grid_ - 1), y = std::clamp(n(1), 0.0, 1.0) * (grid_ - 1);
          const int a = std::min(static_cast<int>(x), grid_ - 2), c = std::min(static_cast<int>(y), grid_ - 2);
          const double fx = x - a, fy = y - c;
          const int base = a * grid_ + c;
          s.idx[r][0] = base;
          s.idx[r][1] = base + 1;
          s.idx[r][2] = base + grid_;
          s.idx[r][3] = base + grid_ + 1;
          s.w[r][0] = (1 - fx) * (1 - fy);
          s.w[r][1] = (1 - fx) * fy;
          s.w[r][2] = fx * (1 - fy);
          s.w[r][3] = fx * fy;
        }
      }
    }
  v_.assign(T + 1, std::vector<double>(cells, 0.0));
  Progress progress("solving the dynamic bandit's grid value iteration", T);
  for (int k = 1; k <= T; ++k) {
    progress.update(k - 1);
    const auto& prev = v_[k - 1];
    auto& cur = v_[k];
    for (size_t c = 0; c < cells; ++c) {
      double best = -1e300;
      for (int arm = 0; arm < 2; ++arm) {
        const Succ& s = succ[c * 2 + arm];
        double vr[2];
        for (int r = 0; r < 2; ++r)
          vr[r] = s.w[r][0] * prev[s.idx[r][0]] + s.w[r][1] * prev[s.idx[r][1]] + s.w[r][2] * prev[s.idx[r][2]] +
                  s.w[r][3] * prev[s.idx[r][3]];
        best = std::max(best, s.pr * (1 + kGamma * vr[1]) + (1 - s.pr) * kGamma * vr[0]);
      }
      cur[c] = best;
    }
  }
}

double DynBanditGridSolver::value(const Eigen::Vector2d& b, int steps_to_go) const {
  if (v_.empty()) throw Error("DynBanditGridSolver: solve() was not called");
  if (steps_to_go <= 0) return 0.0;
  return std::max(q(b, 0, steps_to_go), q(b, 1, steps_to_go));
}

int DynBanditGridSolver::act(const Eigen::VectorXd& belief, int steps_to_go) const {
  if (v_.empty()) throw Error("DynBanditGridSolver: solve() was not called");
  const Eigen::Vector2d b = belief.head<2>();
  const int k = std::clamp(steps_to_go, 1, params_.horizon);
  return q(b, 1, k) > q(b, 0, k) ? 1 : 0;
}

void register_dynbandit_tasks() {
  TaskFamily family;
  family.name = "dynamic_bandit";
  family.help = "Two-armed bandit whose arms switch between two reward probabilities (Markov, symmetric)";
  auto prob = [](const char* name, double def, const char* help) {
    return TaskParam{name, TaskParam::Type::Number, def, 0.0, 1.0, false, false, help};
  };
  family.params = {prob("p1_s0", 0.1, "arm 1 reward probability in its state 0"),
                   prob("p1_s1", 0.9, "arm 1 reward probability in its state 1"),
                   prob("p2_s0", 0.1, "arm 2 reward probability in its state 0"),
                   prob("p2_s1", 0.9, "arm 2 reward probability in its state 1"),
                   prob("stay1", 0.9, "probability that arm 1 keeps its state after a step"),
                   prob("stay2", 0.9, "probability that arm 2 keeps its state after a step"),
                   {"horizon", TaskParam::Type::Int, 300, 1, 100000, false, false, "episode length T"}};
  family.make = [](const nlohmann::json& j) {
    DynBanditParams p;
    p.p[0][0] = j.at("p1_s0").get<double>();
    p.p[0][1] = j.at("p1_s1").get<double>();
    p.p[1][0] = j.at("p2_s0").get<double>();
    p.p[1][1] = j.at("p2_s1").get<double>();
    p.stay[0] = j.at("stay1").get<double>();
    p.stay[1] = j.at("stay2").get<double>();
    p.horizon = j.at("horizon").get<int>();
    return std::make_shared<DynBanditTask>(p);
  };
  register_task_family(family);
  register_task_variant({"dynbandit_sym", "dynamic_bandit()", 188.8});
  register_task_variant({"dynbandit_asym_reward", "dynamic_bandit(p2_s0=0.4,p2_s1=0.6)", 176.8});
  register_task_variant({"dynbandit_asym_transition", "dynamic_bandit(stay2=0.5)", 176.8});
}

std::unique_ptr<BeliefFilter> DynBanditTask::make_filter() const { return std::make_unique<DynBanditFilter>(params_); }

}  // namespace metarl

#include "envs/pomdp/pomdp.h"

#include <algorithm>

#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {

PomdpTask::PomdpTask(std::string file, int horizon)
    : file_(std::move(file)),
      horizon_(horizon),
      model_(std::make_shared<const PomdpModel>(load_pomdp_file(file_))),
      signals_(std::make_shared<const SignalModel>(observation_reward_signal_model(*model_))),
      textbook_(std::make_shared<const SignalModel>(observation_signal_model(*model_))) {
  spec_.name = "pomdp";
  spec_.id = task_string(to_json());
  spec_.obs_dim = model_->num_observations();
  spec_.obs_low = 0.0;
  spec_.obs_high = 1.0;
  spec_.action.discrete = true;
  spec_.action.n = model_->num_actions();
  spec_.action_names = model_->actions;
  spec_.horizon = horizon;
  spec_.discount = model_->discount;
  std::vector<double> rewards = signals_->signal_reward;
  std::sort(rewards.begin(), rewards.end());
  rewards.erase(std::unique(rewards.begin(), rewards.end(), same_reward), rewards.end());
  spec_.reward_min = rewards.front();
  spec_.reward_max = rewards.back();
  const int classes = static_cast<int>(rewards.size());
  if (classes == 2) {
    spec_.reward_likelihood = Likelihood::Bernoulli;
  } else if (classes > 2 && classes <= kPomdpMaxRewardClasses) {
    spec_.reward_likelihood = Likelihood::Categorical;
  } else {
    spec_.reward_likelihood = Likelihood::Gaussian;
  }
  if (spec_.reward_likelihood != Likelihood::Gaussian) spec_.reward_values = rewards;
  spec_.obs_likelihood = Likelihood::Categorical;
}

nlohmann::json PomdpTask::to_json() const { return {{"name", "pomdp"}, {"file", file_}, {"horizon", horizon_}}; }

std::unique_ptr<Env> PomdpTask::make_env() const { return std::make_unique<PomdpEnv>(spec_, model_, signals_); }

std::vector<std::unique_ptr<BayesSolver>> PomdpTask::make_solvers() const {
  std::vector<std::unique_ptr<BayesSolver>> out;
  out.push_back(std::make_unique<PomdpFiniteHorizonSolver>(spec_, signals_, horizon_));
  out.push_back(std::make_unique<PomdpHsviSolver>(spec_, signals_, signals_, horizon_));
  if (model_->discount < 1.0) out.push_back(std::make_unique<PomdpHsviSolver>(spec_, signals_, textbook_, 0));
  return out;
}

namespace {
// An index drawn from row `row` of a column-major matrix (its entries sum to 1), without copying it.
int draw_row(const Eigen::MatrixXd& m, int row, Rng& rng) {
  double u = rng.uniform();
  const int n = static_cast<int>(m.cols());
  for (int j = 0; j < n; ++j) {
    u -= m(row, j);
    if (u < 0) return j;
  }
  for (int j = n - 1; j >= 0; --j)
    if (m(row, j) > 0) return j;
  return n - 1;
}
}  // namespace

void PomdpEnv::reset(Rng& rng, float* obs) {
  state_ = rng.categorical(model_->start.data(), model_->num_states());
  t_ = 0;
  std::fill(obs, obs + spec_.obs_dim, 0.0F);
}

StepResult PomdpEnv::step(const Action& action, Rng& rng, float* obs) {
  const int a = action.index;
  if (a < 0 || a >= model_->num_actions())
    throw Error("pomdp: action " + std::to_string(a) + " outside [0, " + std::to_string(model_->num_actions()) + ")");
  const int next = draw_row(model_->transition[a], state_, rng);
  const int o = draw_row(model_->observation[a], next, rng);
  StepResult r;
  r.reward = model_->reward[a][state_](next, o);
  state_ = next;
  ++t_;
  std::fill(obs, obs + spec_.obs_dim, 0.0F);
  obs[o] = 1.0F;
  r.terminated = t_ >= spec_.horizon;  // the horizon is part of the task (method §3.4)
  return r;
}

Eigen::VectorXd PomdpEnv::hidden_state() const { return Eigen::VectorXd::Unit(model_->num_states(), state_); }

Eigen::VectorXd PomdpEnv::expected_rewards() const { return signals_->reward.row(state_).transpose(); }

void PomdpFilter::update(const Action& action, const float* obs, double reward) {
  const int o = spec_.obs_class(obs);
  const int z = o >= 0 && o < spec_.obs_dim ? signals_->find_signal(o, reward) : -1;
  Eigen::VectorXd posterior;
  if (z < 0 || signals_->update(belief_, action.index, z, &posterior) <= 0.0)
    throw Error("pomdp filter: observation " + std::to_string(o) + " with reward " + std::to_string(reward) +
                " after action " + std::to_string(action.index) + " is impossible under the model " + spec_.id);
  belief_ = posterior;
}

PomdpFiniteHorizonSolver::PomdpFiniteHorizonSolver(TaskSpec spec, std::shared_ptr<const SignalModel> signals,
                                                   int horizon, PomdpSolverSettings settings)
    : spec_(std::move(spec)), signals_(std::move(signals)), horizon_(horizon), settings_(settings) {}

void PomdpFiniteHorizonSolver::solve() {
  exact_ = exact_value_iteration(*signals_, horizon_, settings_.exact);
  if (exact_.feasible) return;
  exact_.stages.clear();
  hsvi_ = std::make_unique<Hsvi>(*signals_, settings_.hsvi(horizon_));
  hsvi_->solve(signals_->start);
}

double PomdpFiniteHorizonSolver::initial_value() const {
  if (hsvi_) return hsvi_->lower(signals_->start, horizon_);
  const auto& top = exact_.stages.at(horizon_);
  return top[best_alpha(top, signals_->start)].values.dot(signals_->start);
}

int PomdpFiniteHorizonSolver::act(const Eigen::VectorXd& belief, int steps_to_go) const {
  if (hsvi_) return hsvi_->act(belief, steps_to_go);
  const auto& stage = exact_.stages.at(std::clamp(steps_to_go, 1, horizon_));
  return stage[best_alpha(stage, belief)].action;
}

nlohmann::json PomdpFiniteHorizonSolver::info() const {
  nlohmann::json out = {{"horizon", horizon_}, {"signals", signals_->num_signals}};
  if (hsvi_) {
    out["method"] = "hsvi";
    out["exact_infeasible"] = exact_.reason;
    out["lower_bound"] = hsvi_->lower(signals_->start, horizon_);
    out["upper_bound"] = hsvi_->upper(signals_->start, horizon_);
    out["converged"] = hsvi_->converged();
    out["trials"] = hsvi_->trials();
  } else {
    size_t most = 0;
    for (const auto& s : exact_.stages) most = std::max(most, s.size());
    out["method"] = "exact_value_iteration";
    out["max_alpha_vectors"] = most;
    out["lower_bound"] = out["upper_bound"] = initial_value();
  }
  return out;
}

PomdpHsviSolver::PomdpHsviSolver(TaskSpec spec, std::shared_ptr<const SignalModel> filter_model,
                                 std::shared_ptr<const SignalModel> solve_model, int horizon,
                                 PomdpSolverSettings settings)
    : spec_(std::move(spec)),
      filter_model_(std::move(filter_model)),
      model_(std::move(solve_model)),
      horizon_(horizon),
      settings_(settings) {
  hsvi_ = std::make_unique<Hsvi>(*model_, settings_.hsvi(horizon_));
}

void PomdpHsviSolver::solve() { hsvi_->solve(model_->start); }

nlohmann::json PomdpHsviSolver::info() const {
  const double lo = initial_value(), hi = upper_bound();
  return {{"horizon", horizon_ > 0 ? nlohmann::json(horizon_) : nlohmann::json("infinite")},
          {"model", model_->signal_observation.empty() ? "observations only (the literature's POMDP)"
                                                       : "observations and rewards (what the agent sees)"},
          {"lower_bound", lo},
          {"upper_bound", hi},
          {"gap", hi - lo},
          {"relative_gap", (hi - lo) / std::max(1.0, std::abs(lo))},
          {"converged", hsvi_->converged()},
          {"trials", hsvi_->trials()},
          {"lower_vectors", hsvi_->lower_size(horizon_)},
          {"upper_points", hsvi_->upper_size(horizon_)},
          {"seconds", hsvi_->seconds()}};
}

void register_pomdp_tasks() {
  TaskFamily family;
  family.name = "pomdp";
  family.help = "any finite POMDP from a Cassandra .POMDP file (path relative to the working directory)";
  family.params = {
      {"file", TaskParam::Type::String, nullptr, 0, 0, false, false, "path to a .POMDP file"},
      {"horizon", TaskParam::Type::Int, 30, 1, 100000, false, false, "episode length T"},
  };
  family.make = [](const nlohmann::json& p) {
    return std::make_shared<PomdpTask>(p.at("file").get<std::string>(), p.at("horizon").get<int>());
  };
  register_task_family(family);
}

std::unique_ptr<BeliefFilter> PomdpTask::make_filter() const { return std::make_unique<PomdpFilter>(spec_, signals_); }

}  // namespace metarl

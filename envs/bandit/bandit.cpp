#include "envs/bandit/bandit.h"

#include "envs/common/registry.h"

namespace metarl {

BanditTask::BanditTask(BanditParams params) : params_(params) {
  spec_.name = "bandit";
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

std::unique_ptr<Env> BanditTask::make_env() const { return std::make_unique<BanditEnv>(spec_, params_); }

std::vector<std::unique_ptr<BayesSolver>> BanditTask::make_solvers() const {
  std::vector<std::unique_ptr<BayesSolver>> out;
  out.push_back(std::make_unique<BanditDPSolver>(params_));
  out.push_back(std::make_unique<BanditGittinsSolver>(params_));
  return out;
}

void BanditEnv::reset(Rng& rng, float* /*obs*/) {
  theta_[0] = rng.uniform();  // Beta(1, 1)
  theta_[1] = rng.uniform();
  t_ = 0;
}

StepResult BanditEnv::step(const Action& action, Rng& rng, float* /*obs*/) {
  StepResult r;
  ++t_;
  r.reward = rng.bernoulli(theta_[action.index]) ? 1.0 : 0.0;
  r.terminated = t_ >= params_.horizon;  // the horizon is part of the task (method §3.4)
  return r;
}

Eigen::VectorXd BanditEnv::hidden_state() const {
  Eigen::VectorXd h(2);
  h << theta_[0], theta_[1];
  return h;
}

void register_bandit_tasks() {
  TaskFamily family;
  family.name = "bandit";
  family.help = "Two-armed Bernoulli bandit, arms ~ Beta(1, 1) per episode";
  family.params = {{"horizon", TaskParam::Type::Int, 40, 1, 1000, false, false, "pulls per episode T"}};
  family.make = [](const nlohmann::json& p) {
    BanditParams params;
    params.horizon = p.at("horizon").get<int>();
    return std::make_shared<BanditTask>(params);
  };
  register_task_family(family);
  register_task_variant({"bandit", "bandit(horizon=40)", 25.3});
}

std::unique_ptr<BeliefFilter> BanditTask::make_filter() const { return std::make_unique<BanditFilter>(); }

}  // namespace metarl

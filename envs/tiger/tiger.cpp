#include "envs/tiger/tiger.h"

#include <sstream>

#include "envs/common/evaluate.h"
#include "envs/common/registry.h"

namespace metarl {

TigerTask::TigerTask(TigerParams params) : params_(params) {
  spec_.name = "tiger";
  spec_.id = task_string(to_json());
  spec_.obs_dim = 2;
  spec_.obs_low = 0.0;
  spec_.obs_high = 1.0;
  spec_.action.discrete = true;
  spec_.action.n = 3;
  spec_.horizon = params.horizon;
  spec_.reward_min = TigerParams::kTigerReward;
  spec_.reward_max = TigerParams::kTreasureReward;
  spec_.reward_likelihood = Likelihood::Categorical;
  spec_.reward_values = {TigerParams::kTigerReward, TigerParams::kListenReward, TigerParams::kTreasureReward};
  spec_.obs_likelihood = Likelihood::Categorical;
  spec_.action_names = {"open-left", "open-right", "listen"};
}

nlohmann::json TigerTask::to_json() const {
  return {{"name", "tiger"},
          {"accuracy", params_.accuracy},
          {"horizon", params_.horizon},
          {"stay_prob", params_.stay_prob}};
}

std::unique_ptr<BatchPolicy> TigerTask::make_baseline_policy() const {
  return std::make_unique<FixedActionPolicy>(TigerParams::kListen, "always_listen");
}

std::unique_ptr<Env> TigerTask::make_env() const { return std::make_unique<TigerEnv>(spec_, params_); }

std::vector<std::unique_ptr<BayesSolver>> TigerTask::make_solvers() const {
  std::vector<std::unique_ptr<BayesSolver>> out;
  out.push_back(std::make_unique<TigerAlphaSolver>(params_));
  out.push_back(std::make_unique<TigerGridSolver>(params_));
  return out;
}

void TigerEnv::reset(Rng& rng, float* obs) {
  tiger_left_ = rng.bernoulli(0.5);
  t_ = 0;
  obs[0] = obs[1] = 0.0F;
}

StepResult TigerEnv::step(const Action& action, Rng& rng, float* obs) {
  StepResult r;
  ++t_;
  obs[0] = obs[1] = 0.0F;
  if (action.index == TigerParams::kListen) {
    r.reward = TigerParams::kListenReward;
    const bool correct = rng.bernoulli(params_.accuracy);
    const bool heard_left = correct ? tiger_left_ : !tiger_left_;
    obs[heard_left ? 0 : 1] = 1.0F;
    if (!rng.bernoulli(params_.stay_prob)) tiger_left_ = !tiger_left_;
  } else {
    const bool opened_left = action.index == TigerParams::kOpenLeft;
    r.reward = opened_left == tiger_left_ ? TigerParams::kTigerReward : TigerParams::kTreasureReward;
    r.terminated = true;
  }
  // The horizon is part of the task (method §3.4): reaching it ends the episode.
  if (t_ >= params_.horizon) r.terminated = true;
  return r;
}

Eigen::VectorXd TigerEnv::hidden_state() const { return Eigen::VectorXd::Constant(1, tiger_left_ ? 1.0 : 0.0); }

Eigen::VectorXd TigerEnv::expected_rewards() const {
  Eigen::VectorXd r(3);
  r << (tiger_left_ ? TigerParams::kTigerReward : TigerParams::kTreasureReward),
      (tiger_left_ ? TigerParams::kTreasureReward : TigerParams::kTigerReward), TigerParams::kListenReward;
  return r;
}

void register_tiger_tasks() {
  TaskFamily family;
  family.name = "tiger";
  family.help = "Tiger POMDP; stay_prob < 1 makes the tiger move after each listen (dynamic Tiger)";
  family.params = {
      {"accuracy", TaskParam::Type::Number, 0.85, 0.5, 1.0, true, false,
       "probability that a listen hears the tiger's side"},
      {"horizon", TaskParam::Type::Int, 20, 1, 100000, false, false, "episode length T"},
      {"stay_prob", TaskParam::Type::Number, 1.0, 0.0, 1.0, false, false,
       "probability that the tiger stays after a listen"},
  };
  family.make = [](const nlohmann::json& p) {
    TigerParams params;
    params.accuracy = p.at("accuracy").get<double>();
    params.horizon = p.at("horizon").get<int>();
    params.stay_prob = p.at("stay_prob").get<double>();
    return std::make_shared<TigerTask>(params);
  };
  register_task_family(family);
  register_task_variant({"tiger_s08", "tiger(accuracy=0.8,horizon=20)", 2.9});
  register_task_variant({"tiger_s07", "tiger(accuracy=0.7,horizon=30)", -3.5});
  register_task_variant({"tiger_d08", "tiger(accuracy=0.8,horizon=30,stay_prob=0.9)", -11.5});
  register_task_variant({"tiger_d07", "tiger(accuracy=0.7,horizon=40,stay_prob=0.9)", -21.5});
}

std::unique_ptr<BeliefFilter> TigerTask::make_filter() const { return std::make_unique<TigerFilter>(params_); }

}  // namespace metarl

#include "envs/coin/coin.h"

#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {

CoinTask::CoinTask(CoinParams params) : params_(params) {
  if (!(params.low < params.high)) throw Error("coin: low must be below high");
  spec_.name = "coin";
  spec_.id = task_string(to_json());
  spec_.obs_dim = 2;  // the flip, one-hot (heads, tails); all zero at t = 0
  spec_.action.discrete = true;
  spec_.action.n = 2;
  spec_.action_names = {"heads", "tails"};
  spec_.horizon = params.horizon;
  spec_.reward_min = 0.0;
  spec_.reward_max = 1.0;
  spec_.reward_likelihood = Likelihood::Bernoulli;  // for the predictive agent's reward decoder
  spec_.reward_values = {0.0, 1.0};
  spec_.obs_likelihood = Likelihood::Categorical;
}

nlohmann::json CoinTask::to_json() const {
  return {{"name", "coin"}, {"low", params_.low}, {"high", params_.high}, {"horizon", params_.horizon}};
}

std::unique_ptr<Env> CoinTask::make_env() const { return std::make_unique<CoinEnv>(spec_, params_); }
std::unique_ptr<BeliefFilter> CoinTask::make_filter() const { return std::make_unique<CoinFilter>(params_); }

void CoinEnv::reset(Rng& rng, float* obs) {
  theta_ = rng.bernoulli(0.5) ? params_.high : params_.low;
  t_ = 0;
  obs[0] = obs[1] = 0.0F;
}

StepResult CoinEnv::step(const Action& action, Rng& rng, float* obs) {
  const bool heads = rng.bernoulli(theta_);
  obs[0] = heads ? 1.0F : 0.0F;
  obs[1] = heads ? 0.0F : 1.0F;
  StepResult r;
  r.reward = (action.index == CoinParams::kHeads) == heads ? 1.0 : 0.0;
  r.terminated = ++t_ >= params_.horizon;
  return r;
}

Eigen::VectorXd CoinEnv::expected_rewards() const { return Eigen::Vector2d(theta_, 1.0 - theta_); }

void CoinFilter::update(const Action& /*action*/, const float* obs, double /*reward*/) {
  const bool heads = obs[0] > 0.5F;
  const double like_high = heads ? params_.high : 1.0 - params_.high;
  const double like_low = heads ? params_.low : 1.0 - params_.low;
  p_high_ = p_high_ * like_high / (p_high_ * like_high + (1.0 - p_high_) * like_low);
}

Eigen::VectorXd CoinFilter::expected_rewards() const {
  const double p_heads = p_high_ * params_.high + (1.0 - p_high_) * params_.low;
  return Eigen::Vector2d(p_heads, 1.0 - p_heads);
}

void register_coin_tasks() {
  TaskFamily family;
  family.name = "coin";
  family.help = "call a biased coin (the template task of docs/adding-a-task.md; no Bayes solver)";
  family.params = {
      {"low", TaskParam::Type::Number, 0.2, 0.0, 1.0, false, false, "P(heads) of the first coin"},
      {"high", TaskParam::Type::Number, 0.8, 0.0, 1.0, false, false, "P(heads) of the second coin (above low)"},
      {"horizon", TaskParam::Type::Int, 20, 1, 100000, false, false, "calls per episode T"}};
  family.make = [](const nlohmann::json& p) {
    return std::make_shared<CoinTask>(
        CoinParams{p.at("low").get<double>(), p.at("high").get<double>(), p.at("horizon").get<int>()});
  };
  register_task_family(family);
}

}  // namespace metarl

#include <cmath>
#include <string>

#include "core/error.h"
#include "envs/common/env.h"

namespace metarl {

const char* likelihood_name(Likelihood likelihood) {
  switch (likelihood) {
    case Likelihood::None:
      return "none";
    case Likelihood::Bernoulli:
      return "bernoulli";
    case Likelihood::Categorical:
      return "categorical";
    case Likelihood::Gaussian:
      return "gaussian";
  }
  return "?";
}

int TaskSpec::reward_class(double reward) const {
  for (size_t k = 0; k < reward_values.size(); ++k)
    if (std::abs(reward_values[k] - reward) <= 1e-6) return static_cast<int>(k);
  return -1;
}

int TaskSpec::obs_class(const float* obs) const {
  int hot = obs_dim;  // all zero: "no observation"
  for (int d = 0; d < obs_dim; ++d) {
    if (obs[d] == 0.0F) continue;
    if (obs[d] != 1.0F || hot != obs_dim) return -1;
    hot = d;
  }
  return hot;
}

void check_action(const TaskSpec& spec, const Action& action, int env) {
  // Every env step passes here: the message is built only for a bad action.
  auto who = [&] { return spec.id + ": " + (env >= 0 ? "env " + std::to_string(env) + "'s action" : "action"); };
  if (spec.action.discrete) {
    if (action.index < 0 || action.index >= spec.action.n)
      throw Error(who() + " " + std::to_string(action.index) + " is not in [0, " + std::to_string(spec.action.n) + ")");
    return;
  }
  if (action.values == nullptr)
    throw Error(who() + ": a box action needs " + std::to_string(spec.action.dim()) + " values");
  for (int d = 0; d < spec.action.dim(); ++d)
    if (!std::isfinite(action.values[d]))
      throw Error(who() + " has a non-finite value (" + std::to_string(action.values[d]) + " at " + std::to_string(d) +
                  "): a box action is " + std::to_string(spec.action.dim()) + " finite numbers");
}

}  // namespace metarl

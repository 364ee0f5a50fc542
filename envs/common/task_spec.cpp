#include <cmath>

#include "metarl/env.h"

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

}  // namespace metarl

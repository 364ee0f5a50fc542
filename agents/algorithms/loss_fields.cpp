#include "agents/algorithms/loss_fields.h"

#include <limits>

namespace metarl {

std::vector<ConfigField> loss_fields() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return {
      number_field("loss.entropy_coef", 0.01, 0, kInf, "Entropy bonus beta_e (paper Tiger: 0.3)."),
      number_field(
          "loss.entropy_coef_final", -1, -1, kInf,
          "Entropy coefficient reached by linear annealing at the last update; -1 keeps loss.entropy_coef constant."),
      number_field("loss.value_coef", 0.5, 0, kInf,
                   "Value-loss coefficient beta_V in 1/2 beta_V delta^2 (paper Tiger: 0.1)."),
      number_field("loss.max_grad_norm", 0.5, 0, kInf, "Gradient-norm clipping threshold; 0 disables clipping."),
      number_field("loss.reward_scale", 0.01, 0, kInf,
                   "Rewards are multiplied by this in the loss targets only (the network input keeps raw rewards). "
                   "Tiger's raw -100/+10/-1 with value_coef 0.5 sticks at always-listen; 0.01 learns. Paper preset: 1.",
                   true),
      bool_field("loss.bootstrap_truncation", false,
                 "Bootstrap the return with V(x_T) when the env reports a truncation: an episode cut by a time "
                 "limit that is not part of the task. Every task's horizon ends its episode (method §3.4: "
                 "`terminated`, no bootstrap), so this changes nothing on the built-in tasks."),
      bool_field("loss.normalize_rewards", false,
                 "Divide the rewards of the loss targets by a running standard deviation of the discounted "
                 "return (VariBAD's norm_rew_for_policy; updated every step, kept in checkpoints). The VAE and the "
                 "network input keep raw rewards. Applies after loss.reward_scale, which it then cancels; every "
                 "algorithm."),
  };
}

std::vector<ConfigAlias> loss_former_names() {
  std::vector<ConfigAlias> out;  // loss.X was a2c.X, for every X
  for (const ConfigField& f : loss_fields()) out.push_back({"a2c." + f.path.substr(f.path.find('.') + 1), f.path});
  return out;
}

}  // namespace metarl

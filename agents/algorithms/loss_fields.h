#pragma once
// The loss.* keys: the actor-critic loss's coefficients and targets that every algorithm
// shares (entropy and value coefficients, gradient clipping, the rewards of the targets).
// Each algorithm's own keys are its group's (a2c.*, ppo.*). No LibTorch here: the config
// schema reads the declarations.
#include <vector>

#include "core/config.h"

namespace metarl {

std::vector<ConfigField> loss_fields();
// Their names before the group existed (a2c.*, though PPO read them too).
std::vector<ConfigAlias> loss_former_names();

}  // namespace metarl

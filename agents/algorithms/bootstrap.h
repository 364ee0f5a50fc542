#pragma once
// The bootstrap of the returns (method §3.4) for an episode cut by a time limit that is not
// part of its task; no built-in task truncates.
#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "agents/policy/recurrent_agent.h"

namespace metarl {

// V(x_len) of each episode cut by a time limit (truncated[i]), at row len of a [T + 1, N]
// tensor and zero elsewhere, from the rollout's inputs [T + 1, N, D]; undefined when no
// episode was cut.
torch::Tensor truncation_values(RecurrentAgentImpl& net, const torch::Tensor& inputs, const std::vector<int>& lengths,
                                const std::vector<uint8_t>& truncated);

}  // namespace metarl

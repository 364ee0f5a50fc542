#include "agents/algorithms/bootstrap.h"

namespace metarl {

// Rare, so these few episodes are simply replayed through the network's forward.
torch::Tensor truncation_values(RecurrentAgentImpl& net, const torch::Tensor& inputs, const std::vector<int>& lengths,
                                const std::vector<uint8_t>& truncated) {
  std::vector<int64_t> envs;
  for (size_t i = 0; i < truncated.size(); ++i)
    if (truncated[i]) envs.push_back(static_cast<int64_t>(i));
  if (envs.empty()) return {};
  torch::NoGradGuard no_grad;
  const auto m = static_cast<int64_t>(envs.size());
  const torch::Tensor values =
      net.forward(inputs.index_select(1, torch::tensor(envs)), net.initial_state(m)).values.contiguous();
  torch::Tensor out = torch::zeros({inputs.size(0), static_cast<int64_t>(lengths.size())});
  for (int64_t j = 0; j < m; ++j) {
    const int len = lengths[envs[j]];
    out[len][envs[j]] = values[len][j];
  }
  return out;
}

}  // namespace metarl

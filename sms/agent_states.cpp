#include "sms/agent_states.h"

#include "core/error.h"
#include "sms/mapper.h"

namespace metarl {

const char* layer_name(AgentLayer layer) { return layer == AgentLayer::Bottleneck ? "bottleneck" : "recurrent"; }

AgentStates teacher_force(RecurrentAgentImpl& net, const ReferenceSet& ref, int batch_episodes) {
  torch::NoGradGuard no_grad;
  const int dim = static_cast<int>(ref.inputs.cols());
  AgentStates out;
  for (int first = 0; first < ref.episodes(); first += batch_episodes) {
    const int n = std::min(batch_episodes, ref.episodes() - first);
    int longest = 0;
    for (int e = first; e < first + n; ++e) longest = std::max(longest, ref.length(e));
    torch::Tensor x = torch::zeros({longest, n, dim});
    auto xa = x.accessor<float, 3>();
    for (int e = 0; e < n; ++e)
      for (int t = 0; t < ref.length(first + e); ++t)
        for (int d = 0; d < dim; ++d) xa[t][e][d] = ref.inputs(ref.episode_start[first + e] + t, d);
    const AgentOutput o = net.forward(x, net.initial_state(n));
    const torch::Tensor b = o.bottleneck.contiguous(), h = o.recurrent.contiguous(), p = o.logits.contiguous();
    if (out.bottleneck.size() == 0) {
      out.bottleneck.resize(ref.steps(), b.size(2));
      out.recurrent.resize(ref.steps(), h.size(2));
      out.policy.resize(ref.steps(), p.size(2));
    }
    const auto ba = b.accessor<float, 3>(), ha = h.accessor<float, 3>(), pa = p.accessor<float, 3>();
    for (int e = 0; e < n; ++e)
      for (int t = 0; t < ref.length(first + e); ++t) {
        const int row = ref.episode_start[first + e] + t;
        for (int k = 0; k < b.size(2); ++k) out.bottleneck(row, k) = ba[t][e][k];
        for (int k = 0; k < h.size(2); ++k) out.recurrent(row, k) = ha[t][e][k];
        for (int k = 0; k < p.size(2); ++k) out.policy(row, k) = pa[t][e][k];
      }
  }
  return out;
}

Eigen::MatrixXf agent_policy_from(RecurrentAgentImpl& net, AgentLayer layer, const Eigen::MatrixXf& states,
                                  const Eigen::MatrixXf& inputs) {
  if (inputs.rows() != states.rows())
    throw Error("agent readout: " + std::to_string(states.rows()) + " states but " + std::to_string(inputs.rows()) +
                " input rows");
  torch::NoGradGuard no_grad;
  const torch::Tensor s = to_tensor(states), x = to_tensor(inputs);
  return to_matrix(layer == AgentLayer::Bottleneck ? net.policy_from_bottleneck(s, x)
                                                   : net.policy_from_recurrent(s, x));
}

MachineActions greedy_actions(const Eigen::MatrixXf& policy, bool continuous) {
  MachineActions a;
  if (continuous) {
    a.values = policy;
    return a;
  }
  a.index.resize(policy.rows());
  for (Eigen::Index r = 0; r < policy.rows(); ++r) {
    Eigen::Index best = 0;
    // First maximum, as the acting policy's greedy choice.
    for (Eigen::Index k = 1; k < policy.cols(); ++k)
      if (policy(r, k) > policy(r, best)) best = k;
    a.index[r] = static_cast<int>(best);
  }
  return a;
}

}  // namespace metarl

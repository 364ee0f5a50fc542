// The RL² agent kind (agent.kind "rl2"): the network of rl2.h, trained end to end by the RL
// algorithm alone (the AgentKind base class).
#include <torch/torch.h>

#include "agents/kinds/agent_kind.h"
#include "agents/kinds/kind_registry.h"
#include "agents/policy/network_init.h"
#include "agents/rl2/rl2.h"
#include "envs/common/env.h"

namespace metarl {

RecurrentAgent make_rl2_net(const RunConfig& config, const TaskSpec& spec) {
  RL2Options o;
  o.input_dim = spec.input_dim();
  o.obs_dim = spec.obs_dim;
  o.action_width = spec.action.input_width();
  o.continuous = !spec.action.discrete;
  o.num_actions = spec.action.discrete ? spec.action.n : spec.action.dim();
  o.hidden_size = config.hidden_size;
  o.bottleneck = config.bottleneck;
  o.mlp_hidden = config.mlp_hidden;
  o.cell = cell_from_name(config.cell);
  o.embed_dim = config.embed_dim;
  if (config.reward_onehot) o.reward_onehot = reward_onehot_for(spec);
  o.init = init_scheme_from_name(config.init);
  return RL2Net(o).ptr();
}

namespace {

std::unique_ptr<AgentKind> make_rl2_kind(const RunConfig& config, const TaskSpec& spec) {
  return std::make_unique<AgentKind>(config, make_agent(config, spec));
}

}  // namespace

AgentKindEntry rl2_kind() { return {"rl2", "RL\\textsuperscript{2}", {}, make_rl2_net, make_rl2_kind}; }

}  // namespace metarl

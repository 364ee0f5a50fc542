#pragma once
// A meta-RL agent in the state machine simulation (method §4.2): teacher-forced on the Bayes
// agent's inputs, its recurrent and bottleneck states at every reference step, and its
// readout from either layer (the layers after it, then the greedy action).
#include <Eigen/Dense>
#include <string>

#include "agents/policy/recurrent_agent.h"
#include "sms/reference.h"

namespace metarl {

enum class AgentLayer { Bottleneck, Recurrent };
const char* layer_name(AgentLayer layer);

struct AgentStates {
  Eigen::MatrixXf bottleneck;  // [steps, B]
  Eigen::MatrixXf recurrent;   // [steps, H]
  Eigen::MatrixXf policy;      // [steps, A]: logits, or Gaussian means, at the agent's own states
  const Eigen::MatrixXf& layer(AgentLayer l) const { return l == AgentLayer::Bottleneck ? bottleneck : recurrent; }
};

// Runs every reference episode through the agent from its initial state, a batch of episodes
// at a time (padded to the longest; the padding comes after each episode so it never reaches
// a recorded step).
AgentStates teacher_force(RecurrentAgentImpl& net, const ReferenceSet& ref, int batch_episodes = 256);

// The agent's policy output from given states of a layer, [steps, A]. `inputs` [steps, D] are
// the network inputs x_t of the same steps: a policy that reads o_t beside its state (the
// predictive agent with agent.policy_obs) gets the step's own o_t, so the readout of a
// mapped state is "what the agent does in that state, seeing what it saw then".
Eigen::MatrixXf agent_policy_from(RecurrentAgentImpl& net, AgentLayer layer, const Eigen::MatrixXf& states,
                                  const Eigen::MatrixXf& inputs);

// Greedy actions from policy outputs: argmax of the logits, or the Gaussian mean.
MachineActions greedy_actions(const Eigen::MatrixXf& policy, bool continuous);

}  // namespace metarl

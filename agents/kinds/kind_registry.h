#pragma once
// The agent kinds by name (agent.kind): what each one is (its traits, read by the config and
// the report) and how to build its network and its training state. A kind lives in its own
// folder and is registered by one line in kinds/kind_list.h. No LibTorch here: the config
// code reads the traits.
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"

namespace metarl {

struct RunConfig;
struct TaskSpec;
class RecurrentAgentImpl;
class AgentKind;
using RecurrentAgent = std::shared_ptr<RecurrentAgentImpl>;

struct KindTraits {
  bool predictive = false;                  // a VAE-trained bottleneck: the vae.* keys apply, bottleneck = 2L
  bool policy_gradient_to_encoder = false;  // the policy's gradient also trains the encoder (joint_rl)
  bool kl = true;                           // false: beta_KL is fixed at 0 (no_kl)
};

struct AgentKindEntry {
  std::string name;   // agent.kind
  std::string label;  // in tables (LaTeX allowed)
  KindTraits traits;
  RecurrentAgent (*make_net)(const RunConfig& config, const TaskSpec& spec);
  std::unique_ptr<AgentKind> (*make_kind)(const RunConfig& config, const TaskSpec& spec);
  // The kind's own config keys (kinds sharing a group return the same list), and its rules of
  // a run config (throws Error naming the key); either may be null.
  std::vector<ConfigField> (*fields)() = nullptr;
  void (*check)(const RunConfig& config, const TaskSpec& spec) = nullptr;
};

// In registration order, which is also the report's column order.
const std::vector<AgentKindEntry>& agent_kinds();
std::vector<std::string> agent_kind_names();
// Throws Error naming the known kinds.
const AgentKindEntry& find_agent_kind(const std::string& name);

// The network of config.agent_kind for this task, its initial weights drawn from the run
// seed's "init" stream.
RecurrentAgent make_agent(const RunConfig& config, const TaskSpec& spec);
// The network with its optimizers and whatever else the kind trains (a fresh run's state).
std::unique_ptr<AgentKind> make_agent_kind(const RunConfig& config, const TaskSpec& spec);

}  // namespace metarl

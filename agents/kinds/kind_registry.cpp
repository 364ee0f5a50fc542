#include "agents/kinds/kind_registry.h"

#include <torch/torch.h>

#include "agents/kinds/agent_kind.h"
#include "agents/trainer/run_config.h"
#include "core/named_entries.h"
#include "core/rng.h"

namespace metarl {

#define METARL_AGENT_KIND(f) AgentKindEntry f();
#include "agents/kinds/kind_list.h"
#undef METARL_AGENT_KIND

const std::vector<AgentKindEntry>& agent_kinds() {
  static const std::vector<AgentKindEntry> kinds = {
#define METARL_AGENT_KIND(f) f(),
#include "agents/kinds/kind_list.h"
#undef METARL_AGENT_KIND
  };
  return kinds;
}

std::vector<std::string> agent_kind_names() { return entry_names(agent_kinds()); }

const AgentKindEntry& find_agent_kind(const std::string& name) { return find_entry(agent_kinds(), name, "agent kind"); }

RecurrentAgent make_agent(const RunConfig& config, const TaskSpec& spec) {
  // Initial weights come from the run seed's "init" stream, nothing else.
  torch::manual_seed(stream_seed(config.seed, "init", 0));
  return find_agent_kind(config.agent_kind).make_net(config, spec);
}

std::unique_ptr<AgentKind> make_agent_kind(const RunConfig& config, const TaskSpec& spec) {
  return find_agent_kind(config.agent_kind).make_kind(config, spec);
}

}  // namespace metarl

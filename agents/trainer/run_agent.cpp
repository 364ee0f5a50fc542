#include "agents/trainer/run_agent.h"

#include "agents/kinds/kind_registry.h"
#include "agents/trainer/evaluation.h"
#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;

nlohmann::json load_run_config_json(const fs::path& run_dir) {
  const fs::path config_path = run_dir / "config.json";
  if (!fs::exists(config_path))
    throw Error("run directory " + run_dir.string() + ": no config.json (not a metarl run)");
  return load_saved_config(config_path.string());
}

RunNetwork load_run_network(const RunConfig& config, const fs::path& run_dir, const std::string& which) {
  RunNetwork loaded;
  loaded.net = make_agent(config, make_task(config.task)->spec());
  loaded.checkpoint = resolve_checkpoint(run_dir, which);
  loaded.state = load_checkpoint(loaded.checkpoint, *loaded.net, {});
  require_checkpoint_of(loaded.checkpoint, loaded.state, config.resolved, *loaded.net);
  loaded.net->eval();
  return loaded;
}

}  // namespace metarl

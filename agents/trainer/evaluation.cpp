#include "agents/trainer/evaluation.h"

#include "agents/policy/agent_policy.h"
#include "agents/trainer/run_agent.h"
#include "agents/trainer/trainer.h"
#include "analysis/report/compare.h"
#include "core/error.h"
#include "core/files.h"
#include "core/run_lock.h"
#include "envs/common/evaluate.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {

// A quick check must not overwrite a long evaluation: checked before evaluating.
void refuse_smaller_replacement(const fs::path& out, int64_t episodes, bool force) {
  if (force || !fs::exists(out)) return;
  int64_t had = 0;
  try {
    had = load_json_file(out.string()).value("episodes", int64_t{0});
  } catch (const Error&) {
    return;  // unreadable: nothing worth keeping
  }
  if (had > episodes)
    throw Error(out.string() + " holds an evaluation of " + std::to_string(had) + " episodes; one of " +
                std::to_string(episodes) + " would replace it: add --force to replace it");
}

}  // namespace

nlohmann::json run_evaluation(const EvalRequest& req, fs::path* written) {
  nlohmann::json result;
  std::shared_ptr<const Task> task;
  std::unique_ptr<BatchPolicy> policy;
  uint64_t seed = req.seed;
  int64_t episodes = req.episodes.value_or(50000);
  int num_envs = req.num_envs;
  std::unique_ptr<RunLock> lock;  // eval writes its result into the run directory
  fs::path out;                   // the result's file in it
  if (!req.run_dir.empty()) {
    lock = std::make_unique<RunLock>(req.run_dir, "eval");
    const RunConfig config =
        RunConfig::from_json(load_run_config_json(req.run_dir), (req.run_dir / "config.json").string());
    seed = config.seed;
    episodes = req.episodes.value_or(config.eval_episodes);
    num_envs = config.eval_num_envs;
    out = req.run_dir / eval_file_name(req.checkpoint, req.task,
                                       episodes == config.eval_episodes ? std::nullopt : std::optional(episodes));
    refuse_smaller_replacement(out, episodes, req.force);
    task = make_task(req.task ? nlohmann::json(*req.task) : config.task);
    const auto trained_task = make_task(config.task);
    if (task->spec().input_dim() != trained_task->spec().input_dim() ||
        task->spec().action.n != trained_task->spec().action.n)
      throw Error("task " + task->spec().id + " has other input or action sizes than the run's task " +
                  trained_task->spec().id);
    const RunNetwork loaded = load_run_network(config, req.run_dir, req.checkpoint);
    const RecurrentAgent& net = loaded.net;
    const fs::path& ckpt = loaded.checkpoint;
    const TrainingState& state = loaded.state;
    policy = std::make_unique<AgentPolicy>(net, config.agent_kind, seed, "eval_actions");
    result["agent"] = config.agent_kind;
    result["run"] = req.run_dir.string();
    result["checkpoint"] = req.checkpoint;
    result["checkpoint_path"] = ckpt.string();
    result["checkpoint_update"] = state.update;
  } else {
    if (!req.task) throw Error("eval: --task is required with --agent");
    task = make_task(*req.task);
    if (req.reference_agent == "bayes") {
      auto solvers = task->make_solvers();
      if (solvers.empty()) throw Error("eval --agent bayes: task " + task->spec().id + " has no Bayes-optimal solver");
      std::shared_ptr<BayesSolver> solver = std::move(solvers.front());
      solve_within_limits(*solver, task->spec().id);
      policy = std::make_unique<BayesPolicy>(solver);
    } else if (req.reference_agent == "random") {
      policy = std::make_unique<RandomPolicy>(seed);
    } else {
      throw Error("eval: unknown --agent '" + req.reference_agent + "' (expected bayes or random)");
    }
    result["agent"] = req.reference_agent;
    result["checkpoint"] = nullptr;
  }

  // The agent and the references play the same evaluation stream of tasks.
  // One progress line for the four stages (sampled, greedy, the random agent, the Bayes agent).
  const double n = static_cast<double>(episodes);
  Progress overall("evaluating " + policy->name() + " and the references on " + task->spec().id, 4 * n);
  const EvalStats sampled = evaluate(*policy, *task, episodes, num_envs, seed, "eval", false, &overall, 0);
  const EvalStats greedy = evaluate(*policy, *task, episodes, num_envs, seed, "eval", true, &overall, n);
  const References refs = compute_references(*task, episodes, seed, num_envs, &overall, 2 * n);
  const TaskVariant* variant = find_variant(*task);
  nlohmann::json cmp =
      compare_with_references(sampled, &greedy, refs, variant ? variant->solved_return : std::optional<double>());
  result["task"] = variant ? variant->id : task->spec().id;
  result["task_id"] = task->spec().id;
  result["seed"] = seed;
  result.update(cmp);

  if (!out.empty()) {
    write_file_atomic(out, result.dump(2) + "\n");
    if (written) *written = out;
  }
  return result;
}

}  // namespace metarl

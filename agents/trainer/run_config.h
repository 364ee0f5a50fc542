#pragma once
// The schema of a run config (every key, its default and meaning; docs/config.md is this
// schema printed) and the typed view the trainer reads.
#include <algorithm>
#include <string>

#include "agents/kinds/kind_registry.h"
#include "core/config.h"

namespace metarl {

const ConfigSchema& run_config_schema();

// A run directory's config.json: the resolved config of its run, so it names every key there
// was when it was written. A key it lacks was added later; it gets the value that reproduces
// what that run did (e.g. agent.embed_dim 0), so older runs evaluate, analyse and resume as
// they trained. Errors name the file.
json load_saved_config(const std::string& path);
// A saved config with the keys added since it was written, at their value before them.
// Former key names are mapped to the current ones first.
json with_keys_added_since(json saved);
// The config a resumed run is compared by: older key names mapped, keys added since at their
// value before, absent keys at their defaults, and without train.updates (which extending a
// run changes). `source` names it in errors.
json canonical_config(const json& config, const std::string& source);
// A short digest of a canonical config (16 hex digits), recorded in each checkpoint.
std::string config_digest(const json& canonical);
// Whether a checkpoint's digest is that of `canonical`, under the keys' current or former names.
bool digest_matches(const std::string& digest, const json& canonical);
// "key.path: a -> b" for every leaf where two configs differ.
std::vector<std::string> differing_keys(const json& a, const json& b, const std::string& prefix = "");

struct RunConfig {
  json resolved;  // the whole resolved config, as saved in the run directory
  std::string source;
  std::vector<std::string> deprecations;  // a line for each former key name `source` used
  uint64_t seed = 1;
  int threads = 1;
  json task;
  // agent
  std::string agent_kind;
  KindTraits kind;           // agent_kind's, from the registry
  std::string cell = "rnn";  // agent.rnn: "rnn" | "gru" (packed path) | "lstm" (general path)
  bool gru() const { return cell == "gru"; }
  int hidden_size = 0, bottleneck = 0, mlp_hidden = 0, decoder_hidden = 0;
  std::string init;   // "torch" | "orthogonal" | "authors"
  int embed_dim = 0;  // 0: no input embeddings
  bool policy_obs = false;
  bool reward_onehot = false;  // agent.reward_input "onehot"
  bool predictive() const { return kind.predictive; }
  // train
  int64_t updates = 0;
  std::string algorithm;           // train.algorithm: a registered algorithm
  bool uniform_behaviour = false;  // train.behaviour "uniform": a fixed random policy acts, untrained
  int num_envs = 0;
  double lr = 0, lr_final = 0, adam_eps = 0;  // lr_final: resolved (= lr when not annealed)
  double anneal_end = 1;                      // train.anneal_end: where the linear schedules end
  int64_t log_interval = 0, checkpoint_interval = 0;
  std::string init_checkpoint;  // empty: initial weights from the seed
  // loss (shared by the algorithms)
  double entropy_coef = 0, entropy_coef_final = 0, value_coef = 0, max_grad_norm = 0, reward_scale = 1;
  bool bootstrap_truncation = false;
  bool normalize_rewards = false;  // loss.normalize_rewards: targets' rewards / running return std
  // The algorithm's own keys (a2c.loss_mean, ppo.*) are read by the algorithm (algorithm_registry.h).
  // The kind's own keys (vae.*) are read by the kind (VAEOptions, kind_registry.h).
  // eval
  int64_t eval_episodes = 0;
  int eval_num_envs = 0;

  // Validates `user` (from `source`) against the schema and reads the typed fields. The
  // task is built once here so a bad task name names the key path.
  static RunConfig from_json(const json& user, const std::string& source);
  // A linear schedule at `progress` (0 at the first update, 1 at the last): `from` at the start,
  // `to` from the fraction train.anneal_end of the run on.
  double annealed(double from, double to, double progress) const {
    return from + std::min(1.0, progress / anneal_end) * (to - from);
  }
};

// The loss coefficients in raw-reward units. The loss is computed on rewards times
// s = loss.reward_scale; with the critic in those units the loss is s * (policy term +
// (beta_V s) value term - (beta_e / s) entropy term), and Adam ignores the overall factor. So
// the run trains as with beta_e / s, beta_V * s and a clipping threshold of max_grad_norm / s
// on raw rewards: the paper's coefficients hold only at s = 1.
json effective_coefficients(const RunConfig& config);

}  // namespace metarl

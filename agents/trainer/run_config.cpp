#include "agents/trainer/run_config.h"

#include <cstdio>
#include <set>

#include "agents/algorithms/algorithm_registry.h"
#include "agents/algorithms/loss_fields.h"
#include "agents/kinds/kind_registry.h"
#include "agents/policy/reward_onehot.h"
#include "analysis/options/analysis_options.h"
#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {

namespace {

// train.algorithm: its choices and their meaning from the registry.
ConfigField algorithm_field() {
  std::string help;
  for (const AlgorithmEntry& a : algorithms())
    help += (help.empty() ? "" : " or ") + ("`" + a.name + "` (" + a.help + ")");
  return choice_field("train.algorithm", "a2c", algorithm_names(),
                      help +
                          ". Every algorithm uses the loss.* coefficients (entropy, value, clipping, reward scale); "
                          "each one's own keys are its group's.");
}

// The run (seed, threads, task) and the network.
std::vector<ConfigField> run_and_agent_fields() {
  return {
      integer_field("seed", 1, 0, 9.0e15, "Run seed; every random stream is hashed from it (method.md, conventions)."),
      integer_field("threads", 1, 1, 256, "LibTorch intra-op threads (at::set_num_threads), set once at start-up."),
      ConfigField{"task", FieldType::Task, "tiger_s08",
                  "Task to train on: a variant id (`tiger_s08`), a task string (`tiger(accuracy=0.7,horizon=30)`) or "
                  "an object (`{\"name\": \"tiger\", \"accuracy\": 0.7}`)."},
      choice_field("agent.kind", "rl2", agent_kind_names(),
                   "Agent kind (method §3): RL², meta-RL with predictive modules, and its ablations `no_kl` "
                   "(beta_KL = 0) and `joint_rl` (the policy gradient also trains the encoder)."),
      choice_field(
          "agent.rnn", "rnn", {"rnn", "gru", "lstm"},
          "Recurrent cell: tanh RNN (paper), GRU or LSTM. The first two act through the packed acting step and "
          "update through the packed recurrence; an LSTM (whose state is h and the cell c) runs the general "
          "path, the network's own LibTorch forward in both, which is slower."),
      integer_field("agent.hidden_size", 64, 1, 8192, "Recurrent units (paper: 256)."),
      integer_field("agent.bottleneck", 4, 1, 4096,
                    "Bottleneck layer width (paper: per task, method §3.5). Predictive kinds: 2L, the mean and "
                    "log-variance of an L-dimensional latent, so it must be even."),
      integer_field("agent.mlp_hidden", 32, 1, 4096, "Hidden layer between bottleneck and heads (paper: 32)."),
      integer_field("agent.decoder_hidden", 32, 1, 4096,
                    "Predictive kinds: hidden ReLU units of each decoder (paper: 32)."),
      choice_field("agent.init", "authors", {"torch", "orthogonal", "authors"},
                   "Initial weights (method §3.1): `torch` LibTorch's U(±1/sqrt(fan_in)) everywhere; `orthogonal` "
                   "orthogonal recurrent weights with zero biases; `authors` that, and the encoder and policy Linear "
                   "layers normc (rows Gaussian, scaled to norm 5/3) with zero biases, as the authors' code."),
      integer_field(
          "agent.embed_dim", 8, 0, 4096,
          "Width of the per-stream ReLU input embeddings before the RNN (observation, previous action, previous "
          "reward: each its own Linear + ReLU). 0 feeds x_t to the RNN as is, as the authors' runs do: their "
          "argument parser's default is 8, but their train.py sets every width to 0 (configs/paper/: 0)."),
      choice_field("agent.reward_input", "raw", {"raw", "onehot"},
                   "How the network reads the previous reward r_{t-1} in x_t: `raw`, one number (method §3.1), or "
                   "`onehot`, a one-hot of the task's finite set of reward values (all zero at t = 0). On the oracle "
                   "bandit the oracle's 0.1 k is otherwise one input column, so telling k from k + 1 is a fine "
                   "regression. Needs a task whose rewards are a finite set (not the cart) with discrete actions."),
      ConfigField{"agent.policy_obs", FieldType::Bool, false,
                  "Predictive kinds: the policy MLP reads the current observation o_t beside b_t (the authors' "
                  "`policy_mlp_use_observations`). Off in the paper's model, whose claim that b_t suffices depends "
                  "on it; with it on, SMS's readout of a bottleneck state also gets that step's o_t."},
  };
}

// The training loop (train.*).
std::vector<ConfigField> training_fields() {
  return {
      integer_field("train.updates", 3000, 1, 1.0e12, "Updates; each is one full episode in every env."),
      algorithm_field(),
      integer_field("train.num_envs", 16, 1, 1000000, "Parallel environments per update (paper: 16)."),
      choice_field(
          "train.behaviour", "agent", {"agent", "uniform"},
          "Who acts in the training rollouts: `agent` (its policy, trained by train.algorithm) or `uniform` (a "
          "fixed uniform random policy over the actions, or uniform in the action box, while the policy's "
          "weights stay untrained): a diagnostic that trains a predictive kind's VAE alone on episodes whose "
          "actions do not depend on it. Needs a kind whose encoder the policy gradient does not train "
          "(`predictive`, `no_kl`)."),
      number_field("train.lr", 7e-4, 0, 1, "Adam learning rate (paper: 5e-5).", true),
      number_field("train.lr_final", -1, -1, 1,
                   "Learning rate reached by linear annealing at the last update; -1 keeps train.lr constant."),
      number_field(
          "train.anneal_end", 1, 0, 1,
          "Fraction of the run at which every linear schedule (train.lr -> train.lr_final, loss.entropy_coef -> "
          "loss.entropy_coef_final, vae.lr -> vae.lr_final) reaches its final value, which it keeps after: 0.5 "
          "trains the second half at the final values (e.g. the encoder frozen by vae.lr_final 0 while the "
          "policy goes on learning). 1: each schedule ends at the last update.",
          true),
      number_field("train.adam_eps", 1e-8, 0, 1, "Adam epsilon.", true),
      integer_field("train.log_interval", 20, 1, 1.0e12, "Updates per row of metrics.csv (and per progress log line)."),
      integer_field(
          "train.checkpoint_interval", 1000, 0, 1.0e12,
          "Write checkpoints/update_<N>.pt every this many updates; 0 writes only untrained.pt and final.pt."),
      string_field("train.init_checkpoint", "",
                   "Start from this checkpoint's model weights (fresh optimizers and counters), e.g. to continue "
                   "training on another task (transfer); a path, relative to the working directory. Empty: initial "
                   "weights from the seed."),
  };
}

// Evaluation (the analysis declares its own keys: analysis/options).
std::vector<ConfigField> eval_fields() {
  return {
      integer_field("eval.episodes", 50000, 1, 1.0e12, "Evaluation episodes for `metarl eval` (method §1.8)."),
      integer_field("eval.num_envs", 1000, 1, 1000000, "Environments stepped in lockstep during evaluation."),
  };
}

}  // namespace

const ConfigSchema& run_config_schema() {
  static const ConfigSchema schema = [] {
    std::vector<ConfigField> fields = run_and_agent_fields();
    const std::vector<ConfigField> training = training_fields(), rest = eval_fields();
    fields.insert(fields.end(), training.begin(), training.end());
    const std::vector<ConfigField> loss = loss_fields();
    fields.insert(fields.end(), loss.begin(), loss.end());
    for (const AlgorithmEntry& a : algorithms()) fields.insert(fields.end(), a.fields.begin(), a.fields.end());
    // The kinds' own keys; kinds that share a group (the predictive kinds' vae.*) declare it once each.
    std::set<std::string> declared;
    for (const ConfigField& f : fields) declared.insert(f.path);
    for (const AgentKindEntry& k : agent_kinds())
      if (k.fields)
        for (const ConfigField& f : k.fields())
          if (declared.insert(f.path).second) fields.push_back(f);
    fields.insert(fields.end(), rest.begin(), rest.end());
    const std::vector<ConfigField> analysis = analysis_fields();
    fields.insert(fields.end(), analysis.begin(), analysis.end());
    return ConfigSchema(std::move(fields), loss_former_names());
  }();
  return schema;
}

json load_saved_config(const std::string& path) {
  json saved = load_json_file(path);
  if (!saved.is_object()) throw Error(path + ": expected a JSON object (a run's resolved config)");
  return with_keys_added_since(run_config_schema().with_current_names(std::move(saved), path));
}

json with_keys_added_since(json saved) {
  saved = run_config_schema().with_current_names(std::move(saved), "saved config");
  // Keys added since run directories were first written, with their value before.
  static const std::vector<std::pair<std::string, json>> added = {
      {"agent.init", "torch"},
      {"agent.embed_dim", 0},
      {"agent.policy_obs", false},
      {"agent.reward_input", "raw"},
      {"loss.bootstrap_truncation", true},
      {"a2c.loss_mean", "valid_steps"},
      {"loss.normalize_rewards", false},
      {"train.algorithm", "a2c"},
      {"train.behaviour", "agent"},
      {"train.anneal_end", 1.0},
      {"ppo.epochs", 4},
      {"ppo.minibatches", 4},
      {"ppo.clip", 0.2},
      {"ppo.value_clip", 0.0},
      {"ppo.gae_lambda", 0.95},
      {"ppo.normalize_advantages", true},
      {"analysis.bayes_state", "belief_and_steps_to_go"},
      {"vae.kl_anneal", 0.0},
      {"vae.free_bits", 0.0},
      {"vae.decode", "step"},
      {"vae.reward_decoder", "action_input"},
  };
  for (const auto& [key, before] : added) {
    const size_t dot = key.find('.');
    json& group = saved[key.substr(0, dot)];
    if (group.is_null()) group = json::object();
    if (group.is_object() && !group.contains(key.substr(dot + 1))) group[key.substr(dot + 1)] = before;
  }
  return saved;
}

json canonical_config(const json& config, const std::string& source) {
  json canonical = run_config_schema().resolve(with_keys_added_since(config), source);
  canonical["train"].erase("updates");  // extending a run is allowed (train --resume --set train.updates)
  return canonical;
}

std::string config_digest(const json& canonical) {
  // FNV-1a over the dump (nlohmann's objects are sorted by key): stable across builds.
  uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : canonical.dump()) h = (h ^ c) * 1099511628211ull;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

bool digest_matches(const std::string& digest, const json& canonical) {
  // Checkpoints written before a rename hold the digest over the former names.
  return digest == config_digest(canonical) ||
         digest == config_digest(run_config_schema().with_former_names(canonical));
}

std::vector<std::string> differing_keys(const json& a, const json& b, const std::string& prefix) {
  std::vector<std::string> out;
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (auto it = a.begin(); it != a.end(); ++it) keys.insert(it.key());
    for (auto it = b.begin(); it != b.end(); ++it) keys.insert(it.key());
    for (const auto& k : keys) {
      const std::string path = prefix.empty() ? k : prefix + "." + k;
      const auto sub = differing_keys(a.value(k, json()), b.value(k, json()), path);
      out.insert(out.end(), sub.begin(), sub.end());
    }
  } else if (a != b) {
    out.push_back(prefix + ": " + a.dump() + " -> " + b.dump());
  }
  return out;
}

json effective_coefficients(const RunConfig& c) {
  const double s = c.reward_scale;
  auto pair = [](double configured, double effective) {
    return json{{"configured", configured}, {"effective", effective}};
  };
  return {{"reward_scale", s},
          {"entropy_coef", pair(c.entropy_coef, c.entropy_coef / s)},
          {"entropy_coef_final", pair(c.entropy_coef_final, c.entropy_coef_final / s)},
          {"value_coef", pair(c.value_coef, c.value_coef * s)},
          {"max_grad_norm", pair(c.max_grad_norm, c.max_grad_norm / s)},
          {"meaning",
           "A2C coefficients in raw-reward units: the loss on rewards scaled by s is s * (policy - (beta_e / s) "
           "entropy + (beta_V s) value) and Adam ignores the factor s, so the run trains as with these on raw "
           "rewards (the clipping threshold, on the gradient of the scaled loss, acts as max_grad_norm / s)."}};
}

RunConfig RunConfig::from_json(const json& user, const std::string& source) {
  RunConfig c;
  c.source = source;
  c.resolved = run_config_schema().resolve(user, source, &c.deprecations);
  const json& r = c.resolved;
  std::shared_ptr<const Task> task;
  try {
    task = make_task(r.at("task"));
  } catch (const Error& e) {
    throw Error(source + ": key 'task': " + e.what());
  }
  c.seed = r.at("seed").get<uint64_t>();
  c.threads = r.at("threads").get<int>();
  c.task = r.at("task");
  const json& a = r.at("agent");
  c.agent_kind = a.at("kind").get<std::string>();
  c.kind = find_agent_kind(c.agent_kind).traits;
  c.cell = a.at("rnn").get<std::string>();
  c.hidden_size = a.at("hidden_size").get<int>();
  c.bottleneck = a.at("bottleneck").get<int>();
  c.mlp_hidden = a.at("mlp_hidden").get<int>();
  c.decoder_hidden = a.at("decoder_hidden").get<int>();
  c.init = a.at("init").get<std::string>();
  c.embed_dim = a.at("embed_dim").get<int>();
  c.policy_obs = a.at("policy_obs").get<bool>();
  c.reward_onehot = a.at("reward_input").get<std::string>() == "onehot";
  if (c.reward_onehot) {
    try {
      (void)reward_onehot_for(task->spec());
    } catch (const Error& e) {
      throw Error(source + ": key 'agent.reward_input': \"onehot\": " + e.what());
    }
  }
  if (c.policy_obs && !c.predictive())
    throw Error(source +
                ": key 'agent.policy_obs': true needs a predictive agent kind (RL²'s policy reads its "
                "recurrent state, which already holds o_t)");
  if (c.predictive() && c.bottleneck % 2 != 0)
    throw Error(source + ": key 'agent.bottleneck': " + std::to_string(c.bottleneck) + " is odd; agent kind '" +
                c.agent_kind + "' needs 2L (mean and log-variance of an L-dimensional latent)");
  const json& t = r.at("train");
  c.updates = t.at("updates").get<int64_t>();
  c.num_envs = t.at("num_envs").get<int>();
  c.lr = t.at("lr").get<double>();
  c.adam_eps = t.at("adam_eps").get<double>();
  c.lr_final = t.at("lr_final").get<double>();
  c.anneal_end = t.at("anneal_end").get<double>();
  if (c.lr_final < 0) c.lr_final = c.lr;
  c.algorithm = t.at("algorithm").get<std::string>();
  c.uniform_behaviour = t.at("behaviour").get<std::string>() == "uniform";
  if (c.uniform_behaviour && (!c.predictive() || c.kind.policy_gradient_to_encoder))
    throw Error(source +
                ": key 'train.behaviour': \"uniform\" trains a VAE alone under a fixed random policy; agent "
                "kind '" +
                c.agent_kind + "' has " +
                (c.predictive() ? "an encoder that the policy gradient trains" : std::string("no VAE")) +
                " (use predictive or no_kl)");
  c.log_interval = t.at("log_interval").get<int64_t>();
  c.checkpoint_interval = t.at("checkpoint_interval").get<int64_t>();
  c.init_checkpoint = t.at("init_checkpoint").get<std::string>();
  const json& g = r.at("loss");
  c.entropy_coef = g.at("entropy_coef").get<double>();
  c.value_coef = g.at("value_coef").get<double>();
  c.entropy_coef_final = g.at("entropy_coef_final").get<double>();
  if (c.entropy_coef_final < 0) c.entropy_coef_final = c.entropy_coef;
  c.max_grad_norm = g.at("max_grad_norm").get<double>();
  c.reward_scale = g.at("reward_scale").get<double>();
  c.bootstrap_truncation = g.at("bootstrap_truncation").get<bool>();
  c.normalize_rewards = g.at("normalize_rewards").get<bool>();
  if (!c.kind.kl) {  // no_kl is beta_KL = 0, whatever vae.kl_coef says
    const json& v = r.at("vae");
    const bool explicit_kl = user.contains("vae") && user["vae"].is_object() && user["vae"].contains("kl_coef");
    if (explicit_kl && v.at("kl_coef").get<double>() != 0)
      throw Error(source + ": key 'vae.kl_coef': " + v.at("kl_coef").dump() + " conflicts with agent kind '" +
                  c.agent_kind + "', which is beta_KL = 0");
    c.resolved["vae"]["kl_coef"] = 0.0;
  }
  const json& e = r.at("eval");
  c.eval_episodes = e.at("episodes").get<int64_t>();
  c.eval_num_envs = e.at("num_envs").get<int>();
  for (const AlgorithmEntry& a : algorithms())
    if (a.check) a.check(c, a.name == c.algorithm);
  if (const auto check = find_agent_kind(c.agent_kind).check) check(c, task->spec());
  return c;
}

}  // namespace metarl

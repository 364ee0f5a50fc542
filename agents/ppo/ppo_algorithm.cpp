// PPO as a training algorithm (ppo.h): the rollout's log-probabilities and values from the
// acting step's states, lambda-returns, then ppo.epochs passes over ppo.minibatches random
// subsets of the envs, one optimizer step each. The agent kind's own training (the VAE) is
// one step per update, taken with the last minibatch's: until then a kind whose policy step
// leaves the recurrent states unchanged (predictive) replays its episodes from the acting
// step's states, and every other pass recomputes them from the episodes' start.
#include <fmt/format.h>

#include <limits>
#include <numeric>

#include "agents/algorithms/algorithm.h"
#include "agents/algorithms/bootstrap.h"
#include "agents/ppo/ppo.h"
#include "core/error.h"
#include "core/rng.h"

namespace metarl {
namespace {

// The envs of one minibatch, packed; the whole rollout's packing when it holds every env.
struct Minibatch {
  torch::Tensor envs;  // [m] int64, ascending
  std::vector<int> lengths;
  PackedSteps packed;
  torch::Tensor rows;  // [K_m]: the rollout's padded row (t * N + env) of each packed row
};

Minibatch select_envs(const Rollout& rollout, std::vector<int64_t> envs) {
  std::sort(envs.begin(), envs.end());
  Minibatch mb;
  mb.envs = torch::tensor(envs, torch::kInt64);
  for (int64_t e : envs) mb.lengths.push_back(rollout.lengths[e]);
  mb.packed = pack_episodes(mb.lengths);
  // The packed index is t * m + j; the rollout's row of env envs[j] at t is t * N + envs[j].
  const auto m = static_cast<int64_t>(envs.size()), N = static_cast<int64_t>(rollout.lengths.size());
  const torch::Tensor t = mb.packed.index.div(m, "floor"), j = mb.packed.index.remainder(m);
  mb.rows = t * N + mb.envs.index_select(0, j);
  return mb;
}

// The ppo.* keys, typed.
struct PPOOptions {
  int epochs = 1, minibatches = 1;
  double clip = 0, value_clip = 0, gae_lambda = 1;
  bool normalize_advantages = false;
  explicit PPOOptions(const RunConfig& config) {
    const json& p = config.resolved.at("ppo");
    epochs = p.at("epochs").get<int>();
    minibatches = p.at("minibatches").get<int>();
    clip = p.at("clip").get<double>();
    value_clip = p.at("value_clip").get<double>();
    gae_lambda = p.at("gae_lambda").get<double>();
    normalize_advantages = p.at("normalize_advantages").get<bool>();
  }
};

// Rows of a padded [T, N, ...] tensor.
torch::Tensor rows_of(const torch::Tensor& padded, const torch::Tensor& rows) {
  return padded.flatten(0, 1).index_select(0, rows);
}

class PPO : public Algorithm {
 public:
  PPO(const RunConfig& config, const TaskSpec& spec) : config_(config), options_(config), gamma_(spec.discount) {}

  void declare_metrics(IntervalMetrics& m) const override {
    for (const char* c : {"losses/policy", "losses/value", "losses/entropy", "losses/total", "losses/grad_norm",
                          "losses/approx_kl", "losses/clip_fraction"})
      m.declare_mean(c);
  }
  std::string describe() const override {
    return fmt::format(
        "ppo: {} epoch(s) x {} minibatch(es) of whole episodes | clip {} | value clip {} | GAE lambda {} | "
        "advantages {}",
        options_.epochs, options_.minibatches, options_.clip, options_.value_clip, options_.gae_lambda,
        options_.normalize_advantages ? "normalized" : "as they are");
  }

  void update(const Rollout& rollout, AgentKind& kind, const UpdateContext& ctx, IntervalMetrics& m) override {
    const PackedRollout pr(rollout);
    const Targets targets = rollout_targets(rollout, *kind.net(), pr);
    const int N = pr.batch.num_envs, M = options_.minibatches, E = options_.epochs;
    std::vector<int64_t> order(N);
    std::iota(order.begin(), order.end(), 0);
    // The minibatches' envs: the update's own stream, so nothing else needs saving to resume.
    Rng shuffle(config_.seed, "ppo_minibatches", static_cast<uint64_t>(ctx.update));
    for (int epoch = 0; epoch < E; ++epoch) {
      if (M > 1)
        for (int i = N - 1; i > 0; --i) std::swap(order[i], order[shuffle.below(static_cast<uint64_t>(i) + 1)]);
      for (int b = 0; b < M; ++b) {
        const bool first = epoch == 0 && b == 0, last = epoch == E - 1 && b == M - 1;
        const std::vector<int64_t> envs(order.begin() + (static_cast<int64_t>(b) * N) / M,
                                        order.begin() + (static_cast<int64_t>(b + 1) * N) / M);
        step(rollout, kind, ctx, m, pr, targets, envs, first || kind.policy_step_keeps_states(), last);
      }
    }
  }

 private:
  // What the update trains towards, in the rollout's padded [T, N] rows.
  struct Targets {
    torch::Tensor old_log_probs;  // [T * N] double
    torch::Tensor old_values;     // [T * N] float
    torch::Tensor returns;        // [T * N] float: the lambda-returns
    torch::Tensor advantages;     // [T * N] double: returns - old_values
  };

  Targets rollout_targets(const Rollout& rollout, RecurrentAgentImpl& net, const PackedRollout& pr) const {
    const PackedSteps& packed = pr.packed;
    const int T = rollout.steps, N = pr.batch.num_envs;
    Targets out;
    torch::Tensor values = torch::zeros({T + 1, N});
    {
      torch::NoGradGuard no_grad;
      const AgentOutput old = net.forward_packed(pr.batch.packed_inputs, packed, packed.gather(rollout.states), false);
      const torch::Tensor log_std = rollout.continuous ? net.log_std() : torch::Tensor();
      out.old_log_probs =
          packed.scatter(action_log_probs(old.logits, packed.gather(rollout.actions), log_std).unsqueeze(1))
              .flatten(0, 1)
              .squeeze(1);
      values.narrow(0, 0, T).copy_(packed.scatter(old.values));
    }
    if (config_.bootstrap_truncation) {
      const torch::Tensor bootstrap =
          truncation_values(net, pr.batch.episode_inputs, rollout.lengths, rollout.truncated);
      if (bootstrap.defined()) values += bootstrap;
    }
    out.returns = torch::zeros({T, N});
    lambda_returns(rollout.rewards.data_ptr<float>(), values.data_ptr<float>(), rollout.lengths.data(),
                   rollout.truncated.data(), T, N, gamma_, options_.gae_lambda, config_.bootstrap_truncation,
                   out.returns.data_ptr<float>());
    out.old_values = values.narrow(0, 0, T).flatten();
    out.returns = out.returns.flatten();
    out.advantages = out.returns.to(torch::kDouble) - out.old_values.to(torch::kDouble);
    return out;
  }

  void step(const Rollout& rollout, AgentKind& kind, const UpdateContext& ctx, IntervalMetrics& m,
            const PackedRollout& pr, const Targets& targets, const std::vector<int64_t>& envs, bool acting_states,
            bool last) const {
    RecurrentAgentImpl& net = *kind.net();
    const bool whole = static_cast<int>(envs.size()) == pr.batch.num_envs;
    Minibatch mb;
    if (!whole) mb = select_envs(rollout, envs);
    const PackedSteps& packed = whole ? pr.packed : mb.packed;
    const torch::Tensor rows = whole ? pr.packed.index : mb.rows;
    const torch::Tensor inputs =
        whole ? pr.batch.packed_inputs : packed.gather(pr.batch.episode_inputs.index_select(1, mb.envs));
    const torch::Tensor states = acting_states ? rows_of(rollout.states, rows) : torch::Tensor();
    AgentOutput out = net.forward_packed(inputs, packed, states, kind.policy_pass_needs_encoder_graph() && last);
    torch::Tensor adv = targets.advantages.index_select(0, rows);
    if (options_.normalize_advantages && adv.size(0) > 1) adv = (adv - adv.mean()) / (adv.std() + 1e-8);
    const torch::Tensor log_std = rollout.continuous ? net.log_std() : torch::Tensor();
    PPOSettings s;
    s.clip = options_.clip;
    s.value_clip = options_.value_clip;
    s.value_coef = config_.value_coef;
    s.entropy_coef = entropy_coef_at(config_, ctx.progress);
    const PPOGradients g = ppo_gradients(
        out.logits, out.values, rows_of(rollout.actions, rows), targets.old_log_probs.index_select(0, rows),
        adv.contiguous(), targets.returns.index_select(0, rows), targets.old_values.index_select(0, rows), s, log_std);
    ctx.check(g.total, "the PPO loss");
    GradientRoots roots;
    roots.add(out.logits, g.logits);
    roots.add(out.values, g.values);
    if (rollout.continuous) roots.add(log_std, g.log_std);
    // The kind's own training rides on the update's last step, once.
    m.add("losses/grad_norm",
          kind.step(std::move(roots), last ? &pr.batch : nullptr, last && whole ? &out : nullptr, m, ctx.check));
    m.add("losses/policy", g.policy);
    m.add("losses/value", g.value);
    m.add("losses/entropy", g.entropy);
    m.add("losses/total", g.total);
    m.add("losses/approx_kl", g.approx_kl);
    m.add("losses/clip_fraction", g.clip_fraction);
  }

  const RunConfig config_;
  const PPOOptions options_;
  const double gamma_;
};

std::unique_ptr<Algorithm> make_ppo(const RunConfig& config, const TaskSpec& spec) {
  return std::make_unique<PPO>(config, spec);
}

void check_ppo(const RunConfig& config, bool selected) {
  const PPOOptions o(config);
  if (selected && o.minibatches > config.num_envs)
    throw Error(config.source + ": key 'ppo.minibatches': " + std::to_string(o.minibatches) +
                " minibatches of whole episodes need at least as many envs (train.num_envs is " +
                std::to_string(config.num_envs) + ")");
}

}  // namespace

AlgorithmEntry ppo_algorithm() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return {
      "ppo",
      "clipped surrogate, GAE(lambda), several epochs over minibatches of whole episodes",
      {integer_field("ppo.epochs", 4, 1, 1000, "PPO: passes over each rollout."),
       integer_field("ppo.minibatches", 4, 1, 1000000,
                     "PPO: minibatches per epoch, each a random subset of whole episodes (envs), replayed from "
                     "their start; at most train.num_envs."),
       number_field("ppo.clip", 0.2, 0, kInf,
                    "PPO: the surrogate's ratio is clipped to [1 - clip, 1 + clip]; 0 disables it."),
       number_field("ppo.value_clip", 0, 0, kInf,
                    "PPO: the value is kept within this of the rollout's value (the larger of the two squared "
                    "errors, as PPO2); 0 disables it."),
       number_field("ppo.gae_lambda", 0.95, 0, 1, "PPO: lambda of the advantages GAE(lambda); 1 gives R_t - V(x_t)."),
       bool_field("ppo.normalize_advantages", true,
                  "PPO: advantages normalized to mean 0 and standard deviation 1 within each minibatch.")},
      check_ppo,
      make_ppo};
}

}  // namespace metarl

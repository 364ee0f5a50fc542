// A2C as a training algorithm (train.algorithm "a2c", method §3.4): one gradient step per
// rollout on whole-episode returns, the loss's gradient written out by a2c_gradients.
#include "agents/a2c/a2c.h"
#include "agents/algorithms/algorithm.h"
#include "agents/algorithms/bootstrap.h"
#include "core/error.h"

namespace metarl {
namespace {

// a2c.loss_mean "horizon": each term summed over the valid steps and divided by horizon x envs.
bool loss_mean_horizon(const RunConfig& config) {
  return config.resolved.at("a2c").at("loss_mean").get<std::string>() == "horizon";
}

class A2C : public Algorithm {
 public:
  A2C(const RunConfig& config, const TaskSpec& spec)
      : config_(config),
        gamma_(spec.discount),
        mean_over_(loss_mean_horizon(config) ? static_cast<double>(spec.horizon) * config.num_envs : 0.0),
        returns_(torch::zeros({spec.horizon, config.num_envs})) {}

  void declare_metrics(IntervalMetrics& m) const override {
    for (const char* c : {"losses/policy", "losses/value", "losses/entropy", "losses/total", "losses/grad_norm"})
      m.declare_mean(c);
  }
  std::string describe() const override {
    return mean_over_ > 0 ? "a2c: one gradient step per rollout, the loss divided by horizon x envs (a2c.loss_mean "
                            "horizon, the authors' averaging)"
                          : "";
  }

  void update(const Rollout& rollout, AgentKind& kind, const UpdateContext& ctx, IntervalMetrics& m) override {
    RecurrentAgentImpl& net = *kind.net();
    const PackedRollout pr(rollout);
    const PackedSteps& packed = pr.packed;
    // The live steps, packed, from the states the acting step computed.
    AgentOutput out = net.forward_packed(pr.batch.packed_inputs, packed, packed.gather(rollout.states),
                                         kind.policy_pass_needs_encoder_graph());
    const torch::Tensor bootstrap = config_.bootstrap_truncation ? truncation_values(net, pr.batch.episode_inputs,
                                                                                     rollout.lengths, rollout.truncated)
                                                                 : torch::Tensor();
    episode_returns(rollout.rewards.data_ptr<float>(), bootstrap.defined() ? bootstrap.data_ptr<float>() : nullptr,
                    rollout.lengths.data(), rollout.truncated.data(), rollout.steps, pr.batch.num_envs, gamma_,
                    bootstrap.defined(), returns_.data_ptr<float>());
    // Packed rows as a [K, 1] batch: every row is a live step.
    const int64_t K = packed.rows();
    const torch::Tensor log_std = rollout.continuous ? net.log_std() : torch::Tensor();
    const A2CGradients loss =
        a2c_gradients(out.logits.view({K, 1, -1}), out.values.view({K, 1}), packed.gather(rollout.actions).unsqueeze(1),
                      packed.gather(returns_).unsqueeze(1), torch::ones({K, 1}), K, config_.value_coef,
                      entropy_coef_at(config_, ctx.progress), log_std, mean_over_);
    ctx.check(loss.total, "the A2C loss");
    GradientRoots roots;
    roots.add(out.logits, loss.logits.view_as(out.logits));
    roots.add(out.values, loss.values.view_as(out.values));
    if (rollout.continuous) roots.add(log_std, loss.log_std);
    m.add("losses/grad_norm", kind.step(std::move(roots), &pr.batch, &out, m, ctx.check));
    m.add("losses/policy", loss.policy);
    m.add("losses/value", loss.value);
    m.add("losses/entropy", loss.entropy);
    m.add("losses/total", loss.total);
  }

 private:
  const RunConfig config_;
  const double gamma_;
  const double mean_over_;  // 0: the valid steps; else horizon x num_envs (a2c.loss_mean)
  torch::Tensor returns_;   // [T, N], refilled every update
};

std::unique_ptr<Algorithm> make_a2c(const RunConfig& config, const TaskSpec& spec) {
  return std::make_unique<A2C>(config, spec);
}

void check_a2c(const RunConfig& config, bool selected) {
  if (!selected && loss_mean_horizon(config))
    throw Error(config.source +
                ": key 'a2c.loss_mean': \"horizon\" is A2C's (the authors' averaging); train.algorithm '" +
                config.algorithm + "' averages over each minibatch's valid steps");
}

}  // namespace

AlgorithmEntry a2c_algorithm() {
  return {"a2c",
          "the paper's, method §3.4: one gradient step per rollout on n-step returns",
          {choice_field("a2c.loss_mean", "valid_steps", {"valid_steps", "horizon"},
                        "A2C: each loss term is averaged over the batch's valid steps (`valid_steps`, method §3.4) or, "
                        "as the authors' code does, summed over them and divided by horizon x num_envs (`horizon`: "
                        "their rollout is padded to the task's horizon after an episode ends), which shrinks an "
                        "update whose episodes end early, and so how often loss.max_grad_norm binds. A2C only.")},
          check_a2c,
          make_a2c};
}

}  // namespace metarl

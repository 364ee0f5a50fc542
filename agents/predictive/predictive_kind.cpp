#include "agents/predictive/predictive_kind.h"

#include <fmt/format.h>

#include <algorithm>

#include "agents/kinds/kind_registry.h"
#include "agents/policy/network_init.h"
#include "agents/predictive/vae_options.h"
#include "agents/trainer/flat_adam.h"
#include "core/error.h"

namespace metarl {

RecurrentAgent make_predictive_net(const RunConfig& config, const TaskSpec& spec) {
  PredictiveOptions o;
  o.input_dim = spec.input_dim();
  o.continuous = !spec.action.discrete;
  o.num_actions = spec.action.discrete ? spec.action.n : spec.action.dim();
  o.action_width = spec.action.input_width();
  o.hidden_size = config.hidden_size;
  o.latent = config.bottleneck / 2;
  o.mlp_hidden = config.mlp_hidden;
  o.decoder_hidden = config.decoder_hidden;
  o.cell = cell_from_name(config.cell);
  o.policy_gradient_to_encoder = config.kind.policy_gradient_to_encoder;
  o.reward_likelihood = spec.reward_likelihood;
  o.reward_classes = static_cast<int>(spec.reward_values.size());
  o.reward_per_action = VAEOptions::from(config).reward_per_action;
  o.obs_likelihood = spec.obs_likelihood;
  o.obs_dim = spec.obs_dim;
  o.embed_dim = config.embed_dim;
  if (config.reward_onehot) o.reward_onehot = reward_onehot_for(spec);
  o.init = init_scheme_from_name(config.init);
  o.policy_obs = config.policy_obs;
  return PredictiveNet(o).ptr();
}

PredictiveKind::PredictiveKind(const RunConfig& config, const TaskSpec& spec, RecurrentAgent net)
    : AgentKind(config, std::move(net)),
      options_(VAEOptions::from(config)),
      vae_(dynamic_cast<PredictiveNetImpl*>(net_.get())),
      spec_(spec),
      vae_flat_(vae_->vae_parameters()),
      vae_params_(vae_flat_.as_list()),
      vae_optimizer_(vae_params_, torch::optim::AdamOptions(options_.lr).eps(options_.adam_eps)),
      settings_(make_vae_settings(spec, options_.kl_coef, options_.gaussian_std, options_.free_bits)),
      vae_rng_(config.seed, "vae", 0) {
  settings_.decode_episode = options_.decode_episode;
  if (options_.buffer_episodes > 0)
    buffer_ = std::make_unique<EpisodeBuffer>(options_.buffer_episodes, spec.horizon, spec.input_dim());
}

void PredictiveKind::declare_metrics(IntervalMetrics& metrics) const {
  for (const char* c : {"losses/elbo", "losses/reward_nll", "losses/obs_nll", "losses/kl", "losses/vae_grad_norm"})
    metrics.declare_mean(c);
  metrics.declare_value("charts/vae_learning_rate");
  if (options_.kl_anneal > 0) metrics.declare_value("charts/kl_coef");
}

std::string PredictiveKind::describe() const {
  const RunConfig& c = config_;
  return fmt::format(
      "vae: latent {} | reward {} | observation {} | beta_KL {}{}{} | lr {} | {} | {} step(s) per update | policy "
      "reads {}",
      c.bottleneck / 2, likelihood_name(spec_.reward_likelihood), likelihood_name(spec_.obs_likelihood),
      options_.kl_coef,
      options_.kl_anneal > 0 ? fmt::format(" (annealed from 0 over {:g} of the updates)", options_.kl_anneal)
                             : std::string(),
      options_.free_bits > 0 ? fmt::format(" max({:g} nats, KL)", options_.free_bits) : std::string(), options_.lr,
      buffer_ ? fmt::format("replay {} episodes, batches of {}", options_.buffer_episodes, options_.batch_episodes)
              : std::string("fresh rollout"),
      options_.steps_per_update, c.policy_obs ? "b_t and o_t" : "b_t");
}

void PredictiveKind::set_progress(double progress, IntervalMetrics& metrics) {
  AgentKind::set_progress(progress, metrics);
  const double lr = config_.annealed(options_.lr, options_.lr_final, progress);
  if (options_.kl_anneal > 0) {
    settings_.kl_coef = options_.kl_coef * std::min(1.0, progress / options_.kl_anneal);
    metrics.set("charts/kl_coef", settings_.kl_coef);
  }
  for (auto& group : vae_optimizer_.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  metrics.set("charts/vae_learning_rate", lr);
}

VAELoss PredictiveKind::vae_step_loss(const UpdateBatch& batch, const AgentOutput* whole, int step) {
  const int L = config_.bottleneck / 2;
  if (buffer_) {
    const EpisodeBatch replay = buffer_->sample(options_.batch_episodes, vae_rng_);
    const int64_t steps = replay.mask.size(0);
    const PackedSteps bp = pack_episodes(replay.mask);
    const torch::Tensor b = vae_->encode_packed(bp.gather(replay.inputs), bp);
    // Drawn padded, as many as before the packing: the stream stays the same.
    const torch::Tensor eps = bp.gather(standard_normal(vae_rng_, {steps, replay.mask.size(1), L}));
    return vae_loss(*vae_, b, bp.gather(replay.inputs, 1), bp, eps, settings_);
  }
  const PackedSteps& packed = *batch.packed;
  const torch::Tensor b = (step == 0 && whole) ? whole->bottleneck : vae_->encode_packed(batch.packed_inputs, packed);
  const torch::Tensor eps = packed.gather(standard_normal(vae_rng_, {batch.steps, batch.num_envs, L}));
  return vae_loss(*vae_, b, packed.gather(batch.episode_inputs, 1), packed, eps, settings_);
}

void PredictiveKind::step_vae(IntervalMetrics* metrics, const FiniteCheck& check) {
  const double norm = clip_flat_gradient(vae_flat_, clip_threshold(options_.max_grad_norm));
  check(norm, "the VAE gradient's norm");
  if (metrics) metrics->add("losses/vae_grad_norm", norm);
  adam_step_flat(vae_optimizer_, vae_flat_);
}

double PredictiveKind::step(GradientRoots roots, const UpdateBatch* batch, const AgentOutput* whole,
                            IntervalMetrics& metrics, const FiniteCheck& check) {
  optimizer_.zero_grad();
  if (!batch) {
    // A step of the policy alone (PPO's later minibatches): under joint_rl its gradient also
    // trains the encoder, through the VAE's optimizer.
    vae_optimizer_.zero_grad();
    torch::autograd::backward(roots.outputs, roots.grads);
    const double norm = step_policy(check);
    if (config_.kind.policy_gradient_to_encoder) step_vae(nullptr, check);
    return norm;
  }
  if (buffer_) buffer_->add(batch->episode_inputs, *batch->lengths);
  double norm = 0;
  // The VAE's first step shares the backward pass with the policy's; its gradients reach only
  // the encoder and decoders (and the encoder also gets the policy gradient under joint_rl).
  for (int step = 0; step < options_.steps_per_update; ++step) {
    const VAELoss vl = vae_step_loss(*batch, whole, step);
    vae_optimizer_.zero_grad();
    const double elbo = vl.total.item<double>();
    check(elbo, "the VAE loss");
    if (step == 0) {
      roots.add(vl.total, torch::ones_like(vl.total));
      torch::autograd::backward(roots.outputs, roots.grads);
      norm = step_policy(check);
    } else {
      vl.total.backward();
    }
    step_vae(&metrics, check);
    metrics.add("losses/elbo", elbo);
    metrics.add("losses/reward_nll", vl.reward_nll.item<double>());
    metrics.add("losses/obs_nll", vl.obs_nll.item<double>());
    metrics.add("losses/kl", vl.kl.item<double>());
  }
  return norm;
}

void PredictiveKind::save_state(TrainingState& state, bool resume_point) const {
  state.vae_rng = vae_rng_.state();
  if (buffer_ && resume_point) state.buffer = buffer_->state();
}

void PredictiveKind::restore_state(const TrainingState& state, const std::string& from, bool resumed) {
  if (!resumed) return;  // transfer: the weights only; the noise and the buffer start afresh
  vae_rng_.set_state(state.vae_rng);
  if (buffer_ && state.buffer)
    buffer_->restore(*state.buffer);
  else if (buffer_ && state.update > 0)
    throw Error("checkpoint " + from +
                ": holds no replay buffer, which only checkpoints/resume.pt keeps; a replay run cannot resume "
                "bit for bit without it");
}

void PredictiveKind::weights_loaded() {
  AgentKind::weights_loaded();
  vae_flat_.repack();
}

bool PredictiveKind::weights_finite() const {
  return AgentKind::weights_finite() && torch::isfinite(vae_flat_.tensor()).all().item<bool>();
}

namespace {
std::unique_ptr<AgentKind> make_predictive_kind(const RunConfig& config, const TaskSpec& spec) {
  return std::make_unique<PredictiveKind>(config, spec, make_agent(config, spec));
}
}  // namespace

AgentKindEntry predictive_kind() {
  return {"predictive", "ours", {true, false, true}, make_predictive_net, make_predictive_kind, vae_fields, check_vae};
}
AgentKindEntry no_kl_kind() {
  return {"no_kl", "no KL", {true, false, false}, make_predictive_net, make_predictive_kind, vae_fields, check_vae};
}
AgentKindEntry joint_rl_kind() {
  return {"joint_rl", "joint RL", {true, true, true}, make_predictive_net, make_predictive_kind, vae_fields, check_vae};
}

}  // namespace metarl

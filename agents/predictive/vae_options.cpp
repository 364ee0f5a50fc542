#include "agents/predictive/vae_options.h"

#include <limits>

#include "agents/trainer/run_config.h"
#include "core/error.h"
#include "envs/common/env.h"

namespace metarl {

std::vector<ConfigField> vae_fields() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return {
      number_field("vae.lr", 1e-3, 0, 1,
                   "Predictive kinds: Adam learning rate of the VAE (encoder and decoders; paper: 7e-5).", true),
      number_field(
          "vae.lr_final", -1, -1, 1,
          "Predictive kinds: VAE learning rate reached by linear annealing at the last update; -1 keeps vae.lr "
          "constant. Annealing stops the encoder's late drift, which the policy otherwise keeps chasing."),
      number_field("vae.adam_eps", 1e-8, 0, 1, "Predictive kinds: Adam epsilon of the VAE optimizer.", true),
      number_field("vae.kl_coef", 0.01, 0, kInf,
                   "Predictive kinds: beta_KL on KL(q_t || q_{t-1}) (paper: 0.01). `no_kl` fixes it at 0."),
      number_field(
          "vae.kl_anneal", 0, 0, 1,
          "Predictive kinds: beta_KL rises linearly from 0 to vae.kl_coef over this fraction of the updates (KL "
          "annealing against posterior collapse: the decoders learn to use the latent before its KL price "
          "is paid); 0 keeps beta_KL constant."),
      number_field(
          "vae.free_bits", 0, 0, kInf,
          "Predictive kinds: free bits against posterior collapse: the KL term of the loss is beta_KL max(lambda, "
          "KL), KL(q_t || q_{t-1}) per valid step of the batch in nats, so the KL is not pushed below lambda; 0 "
          "is the plain ELBO."),
      choice_field(
          "vae.decode", "step", {"step", "episode"},
          "Predictive kinds: what each latent m_t decodes: the outcome of its own step's action (`step`, method "
          "§3.3) or of every step of its episode, past and future (`episode`, VariBAD's decode_past and "
          "decode_future; a change of the paper's model: each latent must explain the whole episode, T^2 "
          "decoder passes an episode). The NLLs are then per latent the mean over its episode's steps."),
      choice_field(
          "vae.reward_decoder", "action_input", {"action_input", "per_action"},
          "Predictive kinds: the reward decoder reads (m_t, a_t) (`action_input`, method §3.3) or m_t alone with "
          "one output head per action (`per_action`, VariBAD's multi-head decoder; discrete actions)."),
      number_field("vae.gaussian_std", 1.0, 0, kInf,
                   "Predictive kinds: standard deviation of the Gaussian likelihoods (cart rewards and observations).",
                   true),
      integer_field(
          "vae.buffer_episodes", 0, 0, 1.0e9,
          "Predictive kinds: replay buffer of recent episodes for the VAE (authors: 100000); 0 trains the VAE "
          "on the fresh rollout only."),
      integer_field("vae.batch_episodes", 25, 1, 1000000,
                    "Predictive kinds: episodes per VAE gradient step drawn from the replay buffer (authors: 25)."),
      integer_field("vae.steps_per_update", 1, 1, 1000, "Predictive kinds: VAE gradient steps per A2C update."),
      number_field("vae.max_grad_norm", 0, 0, kInf,
                   "Predictive kinds: gradient-norm clipping of the VAE; 0 disables it."),
  };
}

VAEOptions VAEOptions::from(const RunConfig& config) {
  const json& v = config.resolved.at("vae");
  VAEOptions o;
  o.lr = v.at("lr").get<double>();
  o.lr_final = v.at("lr_final").get<double>();
  if (o.lr_final < 0) o.lr_final = o.lr;
  o.adam_eps = v.at("adam_eps").get<double>();
  o.kl_coef = v.at("kl_coef").get<double>();
  o.gaussian_std = v.at("gaussian_std").get<double>();
  o.max_grad_norm = v.at("max_grad_norm").get<double>();
  o.buffer_episodes = v.at("buffer_episodes").get<int>();
  o.batch_episodes = v.at("batch_episodes").get<int>();
  o.steps_per_update = v.at("steps_per_update").get<int>();
  o.kl_anneal = v.at("kl_anneal").get<double>();
  o.free_bits = v.at("free_bits").get<double>();
  o.decode_episode = v.at("decode").get<std::string>() == "episode";
  o.reward_per_action = v.at("reward_decoder").get<std::string>() == "per_action";
  return o;
}

void check_vae(const RunConfig& config, const TaskSpec& spec) {
  if (VAEOptions::from(config).reward_per_action && !spec.action.discrete)
    throw Error(config.source + ": key 'vae.reward_decoder': \"per_action\" needs discrete actions (task " + spec.id +
                " has continuous ones)");
}

}  // namespace metarl

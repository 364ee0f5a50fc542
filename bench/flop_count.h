#pragma once
// The matrix-multiply FLOPs (2 x multiply-adds) of one A2C update as it runs today, for
// bench_train's "of peak" column: element-wise work is left out. What runs (agents/):
// - acting, per env step: input embedding, recurrent layer, bottleneck, policy MLP, actor
//   (the acting step computes no value);
// - the update's pass over the rollout: the embedding again (packed_recurrence starts from
//   the acting step's states, so the recurrent layer runs no forward), the bottleneck, the
//   policy MLP with actor and critic; backward: the head's weight gradients and its carry to
//   the bottleneck (RL²; the predictive policy reads a detached belief), and for RL² the
//   encoder's backward (bottleneck, the backward through time, the embedding's weights);
// - the predictive kinds' VAE step, per VAE batch row (the rollout's, or the replayed
//   episodes'): a replayed batch is first encoded (embedding, recurrent layer, bottleneck);
//   the decoders over each decoded pair (a step's own outcome, or every step of its episode
//   under vae.decode episode) forward and backward; the encoder's backward. Further steps
//   of vae.steps_per_update encode again. A GRU's backward through time reads the gates the
//   acting step recorded; a replayed batch's are recomputed (two products).
#include <cstdint>
#include <vector>

namespace metarl {

struct FlopModel {
  bool predictive = false, gru = false;
  int64_t input = 0;                   // x_t's width (after a reward one-hot)
  std::vector<int64_t> embed_streams;  // widths of x_t's streams under an input embedding
  int64_t embed = 0;                   // embedding width per stream (0: none)
  int64_t hidden = 0, bottleneck = 0, mlp = 0, actions = 0, policy_obs = 0;
  // Predictive: the decoders' input widths (latent + action, or latent alone), hidden units
  // and outputs; 0 outputs for no observation decoder.
  int64_t latent = 0, action_width = 0, decoder_hidden = 0, reward_outputs = 0, obs_outputs = 0;
  bool reward_per_action = false, decode_episode = false;
  int64_t num_envs = 0, replay_batch = 0;  // replay_batch 0: the VAE trains on the rollout
  int64_t vae_steps = 1;
  bool joint = false;  // joint_rl: the policy gradient also runs through the encoder
};

// `steps_per_episode`: the run's mean episode length (env steps / (envs x updates)).
inline double flops_per_update(const FlopModel& m, double steps_per_episode) {
  const double G = m.gru ? 3.0 : 1.0;
  double emb = 0;
  for (int64_t w : m.embed_streams) emb += static_cast<double>(w * m.embed);
  const double rnn_in = m.embed > 0 ? static_cast<double>(m.embed_streams.size() * m.embed) : m.input;
  const double H = m.hidden, GH = G * H;
  const double rnn = GH * (rnn_in + H);  // one step's forward
  const double bott = H * m.bottleneck;
  const double mlp = static_cast<double>(m.bottleneck + m.policy_obs) * m.mlp;
  const double actor = static_cast<double>(m.mlp) * m.actions, critic = m.mlp;
  // Backward through time per step: the carry (d_gh W_hh), W_hh's and W_ih's gradients, and
  // the inputs' gradient when an embedding is below; a GRU without a record recomputes gates.
  const double rnn_back = 2 * H * GH + rnn_in * GH + (m.embed > 0 ? rnn_in * GH : 0);
  const double encoder_back = 2 * bott + rnn_back + emb;

  const double rollout_rows = m.num_envs * steps_per_episode;
  double macs = rollout_rows * (emb + rnn + bott + mlp + actor);  // acting
  const bool head_input_grad = !m.predictive || m.joint;
  macs += rollout_rows * (emb + bott + mlp + actor + critic);  // the update's pass
  macs += rollout_rows * (2 * (actor + critic) + mlp + (head_input_grad ? mlp : 0));
  if (!m.predictive || m.joint) macs += rollout_rows * encoder_back;
  if (!m.predictive) return 2 * macs;

  const double episodes = m.replay_batch > 0 ? static_cast<double>(m.replay_batch) : m.num_envs;
  const double rows = episodes * steps_per_episode;
  const double pairs = m.decode_episode ? episodes * steps_per_episode * steps_per_episode : rows;
  const double reward_in = m.latent + (m.reward_per_action ? 0 : m.action_width);
  const double reward_out = m.reward_outputs * (m.reward_per_action ? m.actions : 1);
  double decoders = m.decoder_hidden * (reward_in + reward_out);
  if (m.obs_outputs > 0) decoders += m.decoder_hidden * static_cast<double>(m.latent + m.action_width + m.obs_outputs);
  for (int64_t step = 0; step < m.vae_steps; ++step) {
    const bool encode = m.replay_batch > 0 || step > 0;  // else the update's pass already encoded
    if (encode) macs += rows * (emb + rnn + bott);
    macs += pairs * 3 * decoders;
    // joint_rl's first step on the rollout shares the policy's backward pass (counted above).
    if (!(m.joint && !encode)) macs += rows * encoder_back;
    if (m.gru && encode) macs += rows * GH * (rnn_in + H);  // no record: the gates recomputed
  }
  return 2 * macs;
}

}  // namespace metarl

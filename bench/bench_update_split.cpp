// Where one RL² A2C update's time goes at a given size: one acting step (inference mode,
// softmax read back), the replayed forward over the episode, the loss, zero_grad, backward,
// gradient clipping and the Adam step, each timed over many repetitions on synthetic
// episodes (T steps, N envs, tiger_s08's input and action sizes). Three layouts in one run,
// each step of the way to the trainer's: one tensor per parameter with the autograd loss,
// flat parameter buffers, then the loss's gradient written out (a2c_gradients) and the Eigen
// acting step; and the trainer's since the packed update: the forward reads the acting
// step's states (packed_recurrence) and the backward through time is its own. For deciding
// what to make faster; the real trainer's throughput is bench_train's.
//   ./build/bench/bench_update_split [--hidden 64] [--steps 5] [--repeats 3000]
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>

#include "agents/a2c/a2c.h"
#include "agents/policy/acting_step.h"
#include "agents/recurrence/packed_steps.h"
#include "agents/rl2/rl2.h"
#include "agents/trainer/flat_parameters.h"
#include "agents/trainer/threads.h"

int main(int argc, char** argv) {
  CLI::App app{"Time split of one RL2 A2C update"};
  int hidden = 64, steps = 5, repeats = 3000;
  app.add_option("--hidden", hidden, "Recurrent units");
  app.add_option("--steps", steps, "Steps per episode (T)");
  app.add_option("--repeats", repeats, "Repetitions");
  CLI11_PARSE(app, argc, argv);
  metarl::configure_threads(1);
  metarl::RL2Options o;
  o.input_dim = 6;
  o.num_actions = 3;
  o.hidden_size = hidden;
  for (const int layout : {0, 1, 2, 3}) {
    const bool flat = layout >= 1, written_out = layout >= 2, packed_update = layout == 3;
    metarl::RL2Net net(o);
    // As the trainer does (flat): one buffer for every parameter and one for the gradients.
    std::unique_ptr<metarl::FlatParameters> packed;
    if (flat) packed = std::make_unique<metarl::FlatParameters>(net->parameters());
    const std::vector<torch::Tensor> params = flat ? packed->as_list() : net->parameters();
    torch::optim::Adam opt(params, torch::optim::AdamOptions(7e-4));
    const int N = 16;
    const torch::Tensor x = torch::randn({steps + 1, N, 6});
    const torch::Tensor actions = torch::randint(0, 3, {steps, N}, torch::kInt64);
    const torch::Tensor returns = torch::randn({steps, N}), mask = torch::ones({steps, N});
    using clock = std::chrono::steady_clock;
    double t[7] = {0, 0, 0, 0, 0, 0, 0};
    const torch::Tensor h = net->initial_state(N);
    metarl::ActingStep acting(net->acting_weights());
    const torch::Tensor x0_t = x[0].contiguous();
    const metarl::ActingStep::Matrix x0 = Eigen::Map<const metarl::ActingStep::Matrix>(x0_t.data_ptr<float>(), N, 6);
    metarl::ActingStep::Matrix h_eigen = metarl::ActingStep::Matrix::Zero(N, hidden);
    // The packed layout: every episode `steps` long, the states as the acting step left them.
    const metarl::PackedSteps steps_packed = metarl::pack_episodes(std::vector<int>(N, steps));
    const torch::Tensor x_packed = steps_packed.gather(x);
    torch::Tensor states_packed;
    {
      torch::NoGradGuard no_grad;
      states_packed = steps_packed.gather(net->forward(x, net->initial_state(N)).recurrent).contiguous();
    }
    const int64_t K = steps_packed.rows();
    const torch::Tensor actions_packed = steps_packed.gather(actions).unsqueeze(1);
    const torch::Tensor returns_packed = steps_packed.gather(returns).unsqueeze(1), ones = torch::ones({K, 1});
    for (int r = 0; r < repeats; ++r) {
      clock::time_point c[8];
      c[0] = clock::now();
      if (written_out) {  // the trainer's: the Eigen acting step
        const metarl::ActingStep::Matrix& logits = acting(x0, h_eigen);
        (void)logits;
      } else {
        c10::InferenceMode inference;
        const auto out = net->forward(x.narrow(0, 0, 1), h);
        const auto p = torch::softmax(out.logits[0], -1).contiguous();
        (void)p.data_ptr<float>();
      }
      c[1] = clock::now();
      const auto out = packed_update ? net->forward_packed(x_packed, steps_packed, states_packed)
                                     : net->forward(x, net->initial_state(N));
      c[2] = clock::now();
      metarl::A2CLoss loss;
      metarl::A2CGradients grads;
      if (packed_update)
        grads = metarl::a2c_gradients(out.logits.view({K, 1, -1}), out.values.view({K, 1}), actions_packed,
                                      returns_packed, ones, K, 0.5, 0.01);
      else if (written_out)
        grads = metarl::a2c_gradients(out.logits, out.values, actions, returns, mask, steps, 0.5, 0.01);
      else
        loss = metarl::a2c_loss(out.logits.narrow(0, 0, steps), out.values.narrow(0, 0, steps), actions, returns, mask,
                                0.5, 0.01, torch::Tensor());
      c[3] = clock::now();
      opt.zero_grad();
      c[4] = clock::now();
      if (written_out)
        torch::autograd::backward({out.logits, out.values},
                                  {grads.logits.view_as(out.logits), grads.values.view_as(out.values)});
      else
        loss.total.backward();
      c[5] = clock::now();
      torch::nn::utils::clip_grad_norm_(params, 0.5);
      c[6] = clock::now();
      opt.step();
      c[7] = clock::now();
      for (int k = 0; k < 7; ++k) t[k] += std::chrono::duration<double, std::micro>(c[k + 1] - c[k]).count();
    }
    const char* names[7] = {
        "acting step", packed_update ? "packed forward" : "replay forward", "loss", "zero_grad", "backward", "clip",
        "adam"};
    std::printf("hidden %d, T %d, %d envs, %d repetitions, %s: microseconds per call\n", hidden, steps, N, repeats,
                packed_update ? "packed update from the acting step's states (the trainer)"
                : written_out ? "flat buffers, loss gradient written out, acting step"
                : flat        ? "flat parameter buffers, autograd loss"
                              : "one tensor per parameter, autograd loss");
    double update = 0;
    for (int k = 1; k < 7; ++k) update += t[k] / repeats;
    for (int k = 0; k < 7; ++k) std::printf("  %-15s %8.1f\n", names[k], t[k] / repeats);
    std::printf("  update (all but acting) %.1f; with T acting steps %.1f -> %.0f updates/s\n", update,
                update + steps * t[0] / repeats, 1e6 / (update + steps * t[0] / repeats));
  }
  return 0;
}

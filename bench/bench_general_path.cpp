// What the general path costs against the packed one, for the same network: a GRU's acting
// step through the Eigen packed step against its own LibTorch forward (NetworkStep), and one
// update's forward and backward through packed_recurrence (from the acting step's states)
// against the module's forward over the padded episodes. Then an LSTM of the same width on
// the general path, the only one it has. Synthetic episodes of tiger_s08's sizes (input 6,
// 3 actions), 16 envs; median of alternating repeats.
//   ./build/bench/bench_general_path [--hidden 64] [--steps 20] [--repeats 200]
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>

#include "agents/policy/network_step.h"
#include "agents/recurrence/packed_steps.h"
#include "agents/rl2/rl2.h"
#include "agents/trainer/threads.h"

namespace {
using Clock = std::chrono::steady_clock;
using metarl::AgentStep;

double median_ms(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double time_ms(const std::function<void()>& f) {
  const auto t0 = Clock::now();
  f();
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// One rollout's acting: `steps` steps of `step` for N envs.
void act(AgentStep& step, const std::vector<AgentStep::Matrix>& xs, int64_t state) {
  AgentStep::Matrix h = AgentStep::Matrix::Zero(xs[0].rows(), state);
  for (const auto& x : xs) step(x, h);
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The general path (network forward) against the packed path, one network"};
  int hidden = 64, steps = 20, repeats = 200;
  app.add_option("--hidden", hidden, "Recurrent units");
  app.add_option("--steps", steps, "Steps per episode (T); lengths vary from T/4 to T");
  app.add_option("--repeats", repeats, "Repetitions (alternating)");
  CLI11_PARSE(app, argc, argv);
  metarl::configure_threads(1);
  const int N = 16, D = 6;
  std::vector<int> lengths(N);
  for (int i = 0; i < N; ++i) lengths[i] = std::max(1, steps / 4 + (i * (steps - steps / 4)) / (N - 1));
  const metarl::PackedSteps packed = metarl::pack_episodes(lengths);
  torch::manual_seed(1);
  const torch::Tensor x = torch::randn({steps, N, D});
  std::vector<AgentStep::Matrix> xs;
  for (int t = 0; t < steps; ++t) {
    const torch::Tensor row = x[t].contiguous();
    xs.emplace_back(Eigen::Map<const AgentStep::Matrix>(row.data_ptr<float>(), N, D));
  }
  auto make = [&](metarl::Cell cell) {
    metarl::RL2Options o;
    o.input_dim = D;
    o.num_actions = 3;
    o.hidden_size = hidden;
    o.cell = cell;
    return metarl::RL2Net(o);
  };
  metarl::RL2Net gru = make(metarl::Cell::Gru), lstm = make(metarl::Cell::Lstm);
  metarl::ActingStep gru_packed(gru->acting_weights());
  metarl::NetworkStep gru_general(gru.ptr()), lstm_general(lstm.ptr());
  // The packed update reads the acting step's states: H per row and a GRU's gates (5 H).
  torch::Tensor states = torch::zeros({steps, N, 5 * hidden});
  {
    AgentStep::Matrix h = AgentStep::Matrix::Zero(N, hidden);
    for (int t = 0; t < steps; ++t) {
      gru_packed(xs[t], h);
      auto s = states[t];
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < hidden; ++j) s[i][j] = h(i, j);
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < 4 * hidden; ++j) s[i][hidden + j] = gru_packed.gru_gates()(i, j);
    }
  }
  const torch::Tensor xp = packed.gather(x), sp = packed.gather(states);
  auto update = [&](metarl::RL2Net& net, bool packed_path) {
    net->zero_grad();
    const metarl::AgentOutput out = packed_path ? net->forward_packed(xp, packed, sp) : [&] {
      const metarl::AgentOutput full = net->forward(x, net->initial_state(N));
      metarl::AgentOutput o;
      o.logits = packed.gather(full.logits);
      o.values = packed.gather(full.values);
      return o;
    }();
    (out.logits.sum() + out.values.pow(2).sum()).backward();
  };
  std::vector<double> t[6];
  for (int r = 0; r < repeats; ++r) {
    t[0].push_back(time_ms([&] { act(gru_packed, xs, hidden); }));
    t[1].push_back(time_ms([&] { act(gru_general, xs, hidden); }));
    t[2].push_back(time_ms([&] { update(gru, true); }));
    t[3].push_back(time_ms([&] { update(gru, false); }));
    t[4].push_back(time_ms([&] { act(lstm_general, xs, 2 * hidden); }));
    t[5].push_back(time_ms([&] { update(lstm, false); }));
  }
  const double a0 = median_ms(t[0]), a1 = median_ms(t[1]), u0 = median_ms(t[2]), u1 = median_ms(t[3]);
  const double a2 = median_ms(t[4]), u2 = median_ms(t[5]);
  std::printf("hidden %d, %d envs, episodes %d..%d steps (%lld live rows), %d repeats, 1 thread; median ms\n", hidden,
              N, lengths.front(), lengths.back(), static_cast<long long>(packed.rows()), repeats);
  std::printf("%-34s %10s %10s %10s\n", "", "acting", "update", "both");
  std::printf("%-34s %10.3f %10.3f %10.3f\n", "GRU, packed path", a0, u0, a0 + u0);
  std::printf("%-34s %10.3f %10.3f %10.3f\n", "GRU, general path", a1, u1, a1 + u1);
  std::printf("%-34s %9.2fx %9.2fx %9.2fx\n", "general / packed (same GRU)", a1 / a0, u1 / u0, (a1 + u1) / (a0 + u0));
  std::printf("%-34s %10.3f %10.3f %10.3f\n", "LSTM, general path", a2, u2, a2 + u2);
  std::printf("%-34s %9.2fx %9.2fx %9.2fx\n", "LSTM general / GRU packed", a2 / a0, u2 / u0, (a2 + u2) / (a0 + u0));
  return 0;
}

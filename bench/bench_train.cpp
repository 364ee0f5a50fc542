// RL² and predictive-agent A2C training throughput on tiger_s08: env steps/s and updates/s of the real trainer
// (`metarl::train`, with its metrics and checkpoints), at the paper's size (256-unit RNN,
// bottleneck 4) and at 64 units, 16 envs, 1 thread. Run:
//   ./build/bench/bench_train [--updates N] [--threads T]
#include <sys/resource.h>
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "metarl/core/system.h"
#include "trainer/trainer.h"

int main(int argc, char** argv) {
  CLI::App app{"RL2 and predictive training throughput"};
  int64_t updates = 2000;
  int threads = 1;
  std::string task = "tiger_s08";
  app.add_option("--updates", updates, "Updates per measurement");
  app.add_option("--threads", threads, "LibTorch threads");
  app.add_option("--task", task, "Task");
  CLI11_PARSE(app, argc, argv);
  at::set_num_threads(threads);
  std::printf("BLAS: %s | threads %d | task %s | 16 envs | %lld updates per row\n", metarl::loaded_blas().c_str(),
              at::get_num_threads(), task.c_str(), static_cast<long long>(updates));
  std::printf("%-11s %-8s %-10s %12s %12s %10s %14s\n", "agent", "hidden", "bottleneck", "env_steps/s", "updates/s",
              "seconds", "steps/episode");
  for (const char* kind : {"rl2", "predictive"})
    for (int hidden : {256, 64}) {
      metarl::json user = {
          {"task", task},
          {"agent", {{"kind", kind}, {"hidden_size", hidden}, {"bottleneck", 4}}},
          {"train", {{"updates", updates}, {"num_envs", 16}, {"log_interval", updates}, {"checkpoint_interval", 0}}},
          {"threads", threads}};
      const auto config = metarl::RunConfig::from_json(user, "bench");
      const auto dir = std::filesystem::temp_directory_path() / ("metarl_bench_" + std::to_string(::getpid()));
      std::filesystem::remove_all(dir);
      const auto s = metarl::train(config, dir);
      std::filesystem::remove_all(dir);
      std::printf("%-11s %-8d %-10d %12.0f %12.1f %10.2f %14.2f\n", kind, hidden, 4, s.env_steps / s.wall_seconds,
                  s.updates / s.wall_seconds, s.wall_seconds, static_cast<double>(s.env_steps) / (16.0 * s.updates));
    }
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("peak RSS %.1f MiB\n", ru.ru_maxrss / 1024.0);
  return 0;
}

// The C++ side of the Python policy test: a run's network outputs for an input sequence,
// from the network's own forward over the whole sequence (LibTorch), not from the acting step
// the Python module steps through.
//   policy_trace RUN_DIR CHECKPOINT INPUTS.json  ->  stdout: [T][N][A] outputs as JSON
// INPUTS.json holds [T][N][input_dim] network inputs.
#include <torch/torch.h>

#include <fstream>
#include <iostream>

#include "agents/trainer/run_agent.h"
#include "core/error.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: policy_trace RUN_DIR CHECKPOINT INPUTS.json\n";
    return 2;
  }
  try {
    const std::filesystem::path run_dir = argv[1];
    const metarl::RunConfig config =
        metarl::RunConfig::from_json(metarl::load_run_config_json(run_dir), (run_dir / "config.json").string());
    const metarl::RunNetwork loaded = metarl::load_run_network(config, run_dir, argv[2]);
    std::ifstream in(argv[3]);
    const nlohmann::json inputs = nlohmann::json::parse(in);
    const auto T = static_cast<int64_t>(inputs.size()), N = static_cast<int64_t>(inputs.at(0).size()),
               D = static_cast<int64_t>(inputs.at(0).at(0).size());
    torch::Tensor x = torch::empty({T, N, D});
    for (int64_t t = 0; t < T; ++t)
      for (int64_t i = 0; i < N; ++i)
        for (int64_t d = 0; d < D; ++d) x[t][i][d] = inputs[t][i][d].get<float>();
    torch::NoGradGuard no_grad;
    const torch::Tensor logits = loaded.net->forward(x, loaded.net->initial_state(N)).logits.contiguous();
    nlohmann::json out = nlohmann::json::array();
    for (int64_t t = 0; t < T; ++t) {
      nlohmann::json step = nlohmann::json::array();
      for (int64_t i = 0; i < N; ++i) {
        const torch::Tensor row = logits[t][i];
        step.push_back(std::vector<float>(row.data_ptr<float>(), row.data_ptr<float>() + row.numel()));
      }
      out.push_back(step);
    }
    std::cout << out.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "policy_trace: " << e.what() << "\n";
    return 1;
  }
}

#include "agents/policy/run_policy.h"

#include "agents/policy/agent_policy.h"
#include "agents/policy/network_step.h"
#include "agents/trainer/run_agent.h"
#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {

struct RunPolicy::Impl {
  RunConfig config;
  std::shared_ptr<const Task> task;
  RunNetwork loaded;
  std::unique_ptr<AgentStep> step;
  int64_t state_size = 0;  // the carried state's width
  Rng rng;
  ActingStep::Matrix x, h;
  std::vector<float> outputs, state, probs;
  bool stepped = false;  // outputs hold a step of the current states

  Impl(const std::filesystem::path& run_dir, const std::string& which, uint64_t seed)
      : config(RunConfig::from_json(load_run_config_json(run_dir), (run_dir / "config.json").string())),
        task(make_task(config.task)),
        loaded(load_run_network(config, run_dir, which)),
        step(make_agent_step(loaded.net)),
        state_size(loaded.net->initial_state(1).size(2)),
        rng(seed, "python_actions", 0) {}

  void copy_state_out() { state.assign(h.data(), h.data() + h.size()); }
};

RunPolicy::RunPolicy(const std::filesystem::path& run_dir, const std::string& which, uint64_t seed)
    : impl_(std::make_unique<Impl>(run_dir, which, seed)) {
  reset(1);
}
RunPolicy::~RunPolicy() = default;
RunPolicy::RunPolicy(RunPolicy&&) noexcept = default;
RunPolicy& RunPolicy::operator=(RunPolicy&&) noexcept = default;

const TaskSpec& RunPolicy::spec() const { return impl_->task->spec(); }
const std::string& RunPolicy::kind() const { return impl_->config.agent_kind; }
const std::filesystem::path& RunPolicy::checkpoint() const { return impl_->loaded.checkpoint; }
int64_t RunPolicy::update() const { return impl_->loaded.state.update; }
bool RunPolicy::continuous() const { return impl_->loaded.net->continuous(); }
int RunPolicy::input_dim() const { return spec().input_dim(); }
int RunPolicy::output_dim() const { return impl_->loaded.net->num_actions(); }
int RunPolicy::hidden_size() const { return static_cast<int>(impl_->state_size); }
int RunPolicy::batch() const { return static_cast<int>(impl_->h.rows()); }

std::vector<float> RunPolicy::log_std() const {
  if (!continuous()) return {};
  const torch::Tensor s = impl_->loaded.net->log_std().contiguous();
  return {s.data_ptr<float>(), s.data_ptr<float>() + s.numel()};
}

void RunPolicy::reset(int batch) {
  if (batch < 1) throw Error("policy reset: the batch must hold at least one env (got " + std::to_string(batch) + ")");
  c10::InferenceMode inference;
  const torch::Tensor h0 = impl_->loaded.net->initial_state(batch).contiguous();
  impl_->h = Eigen::Map<const ActingStep::Matrix>(h0.data_ptr<float>(), batch, h0.size(2));
  impl_->stepped = false;
  impl_->copy_state_out();
}

const std::vector<float>& RunPolicy::step(const float* inputs) {
  Impl& p = *impl_;
  p.x = Eigen::Map<const ActingStep::Matrix>(inputs, p.h.rows(), input_dim());
  const ActingStep::Matrix& out = (*p.step)(p.x, p.h);
  p.outputs.assign(out.data(), out.data() + out.size());
  p.stepped = true;
  p.copy_state_out();
  return p.outputs;
}

void RunPolicy::sample(bool greedy, int* indices, float* values) {
  Impl& p = *impl_;
  if (!p.stepped) throw Error("policy: no step to act on since the last reset (call step first)");
  const int n = output_dim();
  const std::vector<float> log_s = log_std();
  for (int i = 0; i < batch(); ++i) {
    const float* row = p.outputs.data() + static_cast<size_t>(i) * n;
    if (continuous())
      sample_gaussian(row, log_s.data(), n, greedy, p.rng, values + static_cast<size_t>(i) * n);
    else
      indices[i] = sample_discrete(row, n, greedy, p.rng, p.probs);
  }
}

const std::vector<float>& RunPolicy::state() const { return impl_->state; }

void RunPolicy::set_state(const float* state) {
  impl_->h = Eigen::Map<const ActingStep::Matrix>(state, batch(), hidden_size());
  impl_->stepped = false;
  impl_->copy_state_out();
}

}  // namespace metarl

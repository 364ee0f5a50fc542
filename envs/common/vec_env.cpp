#include "envs/common/vec_env.h"

#include <algorithm>

#include "core/error.h"
#include "core/resources.h"

namespace metarl {

VecEnv::VecEnv(const Task& task, int num_envs, uint64_t run_seed, const std::string& stream)
    : spec_(task.spec()), input_dim_(task.spec().input_dim()) {
  if (num_envs < 1) throw Error("VecEnv: num_envs must be >= 1");
  // Checked before the first allocation: a count past the memory would otherwise be killed by
  // the kernel part-way (the env object and its stream, then the per-env buffers).
  const double per_env = 512.0 + sizeof(Rng) + 4.0 * input_dim_ + 48.0;
  check_resources({per_env * num_envs, 0, std::to_string(num_envs) + " envs x " + format_bytes(per_env)},
                  std::to_string(num_envs) + " environments of " + spec_.id);
  envs_.reserve(static_cast<size_t>(num_envs));
  rngs_.reserve(static_cast<size_t>(num_envs));
  for (int i = 0; i < num_envs; ++i) {
    envs_.push_back(task.make_env());
    rngs_.emplace_back(run_seed, stream, static_cast<uint64_t>(i));
  }
  const size_t n = static_cast<size_t>(num_envs);
  inputs_.assign(n * input_dim_, 0.0F);
  rewards_.assign(n, 0.0F);
  active_.assign(n, 0);
  terminated_.assign(n, 0);
  truncated_.assign(n, 0);
  returns_.assign(n, 0.0);
  discounted_.assign(n, 0.0);
  lengths_.assign(n, 0);
  discounts_.assign(n, 1.0);
}

void VecEnv::reset_all() {
  std::fill(inputs_.begin(), inputs_.end(), 0.0F);
  for (int i = 0; i < size(); ++i) envs_[i]->reset(rngs_[i], inputs_.data() + static_cast<size_t>(i) * input_dim_);
  std::fill(rewards_.begin(), rewards_.end(), 0.0F);
  std::fill(active_.begin(), active_.end(), 1);
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  std::fill(returns_.begin(), returns_.end(), 0.0);
  std::fill(discounted_.begin(), discounted_.end(), 0.0);
  std::fill(lengths_.begin(), lengths_.end(), 0);
  discounts_.assign(static_cast<size_t>(size()), 1.0);
  num_active_ = size();
  t_ = 0;
}

void VecEnv::reset_one(int i) {
  if (i < 0 || i >= size()) throw Error("VecEnv: no env " + std::to_string(i));
  float* row = inputs_.data() + static_cast<size_t>(i) * input_dim_;
  std::fill(row, row + input_dim_, 0.0F);
  envs_[i]->reset(rngs_[i], row);
  if (!active_[i]) ++num_active_;
  active_[i] = 1;
  rewards_[i] = 0.0F;
  terminated_[i] = truncated_[i] = 0;
  returns_[i] = discounted_[i] = 0.0;
  lengths_[i] = 0;
  discounts_[i] = 1.0;
}

ActionBatch VecEnv::make_actions() const {
  ActionBatch b;
  b.index.assign(size(), 0);
  if (!spec_.action.discrete) b.values.assign(static_cast<size_t>(size()) * spec_.action.dim(), 0.0F);
  return b;
}

void VecEnv::step(const ActionBatch& actions) {
  const bool discrete = spec_.action.discrete;
  const int width = spec_.action.input_width();
  const int dim = spec_.action.dim();
  auto action_of = [&](int i) {
    Action action;
    if (discrete)
      action.index = actions.index[i];
    else
      action.values = actions.values.data() + static_cast<size_t>(i) * dim;
    return action;
  };
  // Every action checked before any env steps: a bad one leaves no env half a step ahead.
  for (int i = 0; i < size(); ++i)
    if (active_[i]) check_action(spec_, action_of(i), i);
  for (int i = 0; i < size(); ++i) {
    if (!active_[i]) continue;
    float* row = inputs_.data() + static_cast<size_t>(i) * input_dim_;
    const Action action = action_of(i);
    const StepResult r = envs_[i]->step(action, rngs_[i], row);
    // x_{t+1} = (o_{t+1}, one-hot a_t or raw a_t, r_t): the env wrote o_{t+1} above.
    float* encoded = row + spec_.obs_dim;
    if (discrete) {
      std::fill(encoded, encoded + width, 0.0F);
      encoded[action.index] = 1.0F;
    } else {
      std::copy(action.values, action.values + dim, encoded);
    }
    encoded[width] = static_cast<float>(r.reward);
    rewards_[i] = static_cast<float>(r.reward);
    returns_[i] += r.reward;
    discounted_[i] += discounts_[i] * r.reward;
    discounts_[i] *= spec_.discount;
    lengths_[i] += 1;
    terminated_[i] = r.terminated ? 1 : 0;
    truncated_[i] = r.truncated ? 1 : 0;
    if (r.terminated || r.truncated) {
      active_[i] = 0;
      --num_active_;
    }
  }
  ++t_;
}

std::vector<Rng::State> VecEnv::rng_states() const {
  std::vector<Rng::State> out;
  for (const auto& r : rngs_) out.push_back(r.state());
  return out;
}

void VecEnv::set_rng_states(const std::vector<Rng::State>& states) {
  if (states.size() != rngs_.size()) throw Error("VecEnv: wrong number of RNG states");
  for (size_t i = 0; i < states.size(); ++i) rngs_[i].set_state(states[i]);
}

}  // namespace metarl

#pragma once
// N envs stepped in lockstep, one episode each between `reset_all` calls, into contiguous
// float32 buffers that tensors can wrap without a copy (EnvPool-style). Row i of `inputs()`
// is env i's network input x_t = (o_t, one-hot a_{t-1}, r_{t-1}) (method §3.1). Env i draws
// from its own stream, seeded stream_seed(run seed, stream tag, i); nothing allocates per step.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "envs/common/env.h"

namespace metarl {

// Actions for every env of a VecEnv: an index per env (discrete) or spec.action.dim()
// values per env (box). Entries of finished envs are ignored.
struct ActionBatch {
  std::vector<int> index;
  std::vector<float> values;
  float* row(int i, int dim) { return values.data() + static_cast<size_t>(i) * dim; }
};

class VecEnv {
 public:
  VecEnv(const Task& task, int num_envs, uint64_t run_seed, const std::string& stream);

  int size() const { return static_cast<int>(envs_.size()); }
  const TaskSpec& spec() const { return spec_; }
  int input_dim() const { return input_dim_; }

  // Starts a new episode (a new task sample) in every env; inputs become (o_0, 0, 0).
  void reset_all();
  // The same for env i alone, its stream continuing (a vector env's autoreset).
  void reset_one(int i);
  ActionBatch make_actions() const;
  // Steps the active envs; finished envs are not stepped.
  void step(const ActionBatch& actions);

  float* inputs() { return inputs_.data(); }
  const float* inputs() const { return inputs_.data(); }
  const float* rewards() const { return rewards_.data(); }          // of the last step
  const uint8_t* active() const { return active_.data(); }          // episode still running
  const uint8_t* terminated() const { return terminated_.data(); }  // ended: by the task or its horizon
  const uint8_t* truncated() const { return truncated_.data(); }    // cut by a time limit (none in §1)
  int num_active() const { return num_active_; }
  int t() const { return t_; }  // lockstep time: steps since reset_all

  double episode_return(int i) const { return returns_[i]; }
  double discounted_return(int i) const { return discounted_[i]; }
  int episode_length(int i) const { return lengths_[i]; }

  Env& env(int i) { return *envs_[i]; }
  const Env& env(int i) const { return *envs_[i]; }
  std::vector<Rng::State> rng_states() const;
  void set_rng_states(const std::vector<Rng::State>& states);

 private:
  TaskSpec spec_;
  int input_dim_;
  std::vector<std::unique_ptr<Env>> envs_;
  std::vector<Rng> rngs_;
  std::vector<float> inputs_, rewards_;
  std::vector<uint8_t> active_, terminated_, truncated_;
  std::vector<double> returns_, discounted_;
  std::vector<int> lengths_;
  int num_active_ = 0;
  int t_ = 0;
  std::vector<double> discounts_;  // gamma^(steps of its episode so far), per env
};

// Anything that acts on a VecEnv: a learner, the Bayes-optimal agent, the random policy.
class BatchPolicy {
 public:
  virtual ~BatchPolicy() = default;
  virtual std::string name() const = 0;
  // Called right after vec.reset_all().
  virtual void begin(const VecEnv& vec) = 0;
  // Writes actions for the active envs, from their current inputs.
  virtual void act(const VecEnv& vec, bool greedy, ActionBatch& actions) = 0;
};

}  // namespace metarl

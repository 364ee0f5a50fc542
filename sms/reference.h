#pragma once
// Reference data of the state machine simulation (method §4.1): the Bayes-optimal agent plays
// freshly sampled tasks, and per step we keep what it saw, believed and did, the hidden task
// state, and the env itself (for E[r | s_t, a] of any action). Row t of an episode is the
// moment before a_t is chosen: its input x_t = (o_t, a_{t-1}, r_{t-1}) has been seen, and its
// belief is the one a_t is chosen from (the alignment of method §4.2).
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "envs/common/belief.h"
#include "envs/common/env.h"

namespace metarl {

// Actions of one machine at every reference step: an index (discrete) or values (box).
struct MachineActions {
  std::vector<int> index;
  Eigen::MatrixXf values;  // [steps, action dim]; empty for discrete tasks
};

struct ReferenceSet {
  TaskSpec spec;
  BeliefLayout state_layout;       // of bayes_states: the belief's segments, then steps-to-go
  std::vector<int> episode_start;  // row of each episode's first step; back() = steps()
  Eigen::MatrixXf inputs;          // [steps, input_dim]: x_t
  Eigen::MatrixXd bayes_states;    // [steps, belief + 1]: b_t and steps-to-go / horizon
  Eigen::MatrixXd hidden;          // [steps, hidden]: the task's hidden state at t
  std::vector<int> steps_to_go;
  MachineActions bayes_actions;                  // what the Bayes agent did
  std::vector<std::shared_ptr<const Env>> envs;  // the env at t, before a_t

  int steps() const { return static_cast<int>(inputs.rows()); }
  int episodes() const { return static_cast<int>(episode_start.size()) - 1; }
  int length(int episode) const { return episode_start[episode + 1] - episode_start[episode]; }
  int belief_dim() const { return static_cast<int>(bayes_states.cols()) - 1; }
};

// The Bayes machine's state for analysis (method §2): the belief, and the steps-to-go as a
// fraction of the horizon (so it is on the scale of the probabilities).
Eigen::VectorXd bayes_machine_state(const Eigen::VectorXd& belief, int steps_to_go, int horizon);

// `episodes` episodes of the solved `solver`'s greedy policy, env i of each batch of `num_envs`
// on stream (seed, stream, i); separate streams give separate tasks.
ReferenceSet collect_reference(const Task& task, std::shared_ptr<const BayesSolver> solver, int episodes, uint64_t seed,
                               const std::string& stream, int num_envs = 100);

// The Bayes machine's readout of (mapped) states: projected onto valid beliefs, the
// steps-to-go and anything observed taken from the reference row, then the Bayes policy.
MachineActions bayes_readout(const BayesSolver& solver, const Eigen::MatrixXf& states, const ReferenceSet& ref);

}  // namespace metarl

#include "sms/reference.h"

#include "core/error.h"
#include "envs/common/evaluate.h"
#include "envs/common/vec_env.h"

namespace metarl {

Eigen::VectorXd bayes_machine_state(const Eigen::VectorXd& belief, int steps_to_go, int horizon) {
  Eigen::VectorXd s(belief.size() + 1);
  s << belief, static_cast<double>(steps_to_go) / static_cast<double>(horizon);
  return s;
}

ReferenceSet collect_reference(const Task& task, std::shared_ptr<const BayesSolver> solver, int episodes, uint64_t seed,
                               const std::string& stream, int num_envs) {
  if (episodes < 1) throw Error("reference data: need at least one episode, got " + std::to_string(episodes));
  const TaskSpec& spec = task.spec();
  const bool discrete = spec.action.discrete;
  const int adim = spec.action.dim();
  ReferenceSet ref;
  ref.spec = spec;
  // Rows are gathered per episode and laid out episode after episode at the end.
  struct Step {
    std::vector<float> input;
    Eigen::VectorXd state, hidden;
    int steps_to_go, action;
    std::vector<float> action_values;
    std::shared_ptr<const Env> env;
  };
  std::vector<std::vector<Step>> per_episode;
  per_episode.reserve(episodes);
  BayesPolicy policy(solver);
  // As in evaluate(): one VecEnv, reset for every batch; of the last batch the first
  // envs' episodes are kept.
  const int n = std::min(num_envs, episodes);
  VecEnv vec(task, n, seed, stream);
  ActionBatch actions = vec.make_actions();
  while (static_cast<int>(per_episode.size()) < episodes) {
    vec.reset_all();
    policy.begin(vec);
    std::vector<std::vector<Step>> steps(n);
    while (vec.num_active() > 0) {
      policy.act(vec, true, actions);
      const int steps_to_go = spec.horizon - vec.t();
      for (int i = 0; i < n; ++i) {
        if (!vec.active()[i]) continue;
        Step s;
        const float* row = vec.inputs() + static_cast<size_t>(i) * vec.input_dim();
        s.input.assign(row, row + vec.input_dim());
        if (ref.state_layout.empty()) {
          ref.state_layout = policy.filter(i).layout();
          const int belief_dim = static_cast<int>(policy.filter(i).belief().size());
          ref.state_layout.push_back({BeliefSegment::Kind::Observed, belief_dim, 1});
        }
        s.state = bayes_machine_state(policy.filter(i).belief(), steps_to_go, spec.horizon);
        s.hidden = vec.env(i).hidden_state();
        s.steps_to_go = steps_to_go;
        s.action = discrete ? actions.index[i] : -1;
        if (!discrete) {
          const float* a = actions.row(i, adim);
          s.action_values.assign(a, a + adim);
        }
        s.env = vec.env(i).clone();
        steps[i].push_back(std::move(s));
      }
      vec.step(actions);
    }
    for (int i = 0; i < n && static_cast<int>(per_episode.size()) < episodes; ++i)
      per_episode.push_back(std::move(steps[i]));
  }

  int total = 0;
  for (const auto& e : per_episode) total += static_cast<int>(e.size());
  const int state_dim = static_cast<int>(per_episode.front().front().state.size());
  const int hidden_dim = static_cast<int>(per_episode.front().front().hidden.size());
  ref.inputs.resize(total, spec.input_dim());
  ref.bayes_states.resize(total, state_dim);
  ref.hidden.resize(total, hidden_dim);
  ref.steps_to_go.reserve(total);
  ref.envs.reserve(total);
  if (discrete)
    ref.bayes_actions.index.reserve(total);
  else
    ref.bayes_actions.values.resize(total, adim);
  int r = 0;
  for (auto& e : per_episode) {
    ref.episode_start.push_back(r);
    for (auto& s : e) {
      ref.inputs.row(r) = Eigen::Map<const Eigen::RowVectorXf>(s.input.data(), spec.input_dim());
      ref.bayes_states.row(r) = s.state.transpose();
      ref.hidden.row(r) = s.hidden.transpose();
      ref.steps_to_go.push_back(s.steps_to_go);
      if (discrete)
        ref.bayes_actions.index.push_back(s.action);
      else
        ref.bayes_actions.values.row(r) = Eigen::Map<const Eigen::RowVectorXf>(s.action_values.data(), adim);
      ref.envs.push_back(std::move(s.env));
      ++r;
    }
  }
  ref.episode_start.push_back(r);
  return ref;
}

MachineActions bayes_readout(const BayesSolver& solver, const Eigen::MatrixXf& states, const ReferenceSet& ref) {
  if (states.rows() != ref.steps() || states.cols() != ref.bayes_states.cols())
    throw Error("Bayes readout: states are " + std::to_string(states.rows()) + " x " + std::to_string(states.cols()) +
                ", the reference has " + std::to_string(ref.steps()) + " x " + std::to_string(ref.bayes_states.cols()));
  const bool discrete = ref.spec.action.discrete;
  const int adim = ref.spec.action.dim();
  const int belief_dim = ref.belief_dim();
  MachineActions out;
  if (discrete)
    out.index.resize(ref.steps());
  else
    out.values.resize(ref.steps(), adim);
  std::vector<float> a(adim);
  for (int r = 0; r < ref.steps(); ++r) {
    const Eigen::VectorXd mapped = states.row(r).transpose().cast<double>();
    const Eigen::VectorXd state = project_belief(ref.state_layout, mapped, ref.bayes_states.row(r).transpose());
    const Eigen::VectorXd belief = state.head(belief_dim);
    if (discrete) {
      out.index[r] = solver.act(belief, ref.steps_to_go[r]);
    } else {
      solver.act_continuous(belief, ref.steps_to_go[r], a.data());
      out.values.row(r) = Eigen::Map<const Eigen::RowVectorXf>(a.data(), adim);
    }
  }
  return out;
}

}  // namespace metarl

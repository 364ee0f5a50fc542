#pragma once
// Any finite POMDP from a `.POMDP` file as a task (method §1.7): `pomdp(file=PATH,horizon=T)`.
// The hidden state is drawn from the file's `start` at reset and follows T; each step shows
// the observation one-hot (all zero at reset) and pays R(a, s, s', o); the episode lasts T
// steps (the file's problem never ends by itself). The task uses the file's discount.
//
// Belief convention: P(s | history) over the file's states. The history includes the
// rewards, as it does for the learning agents, so the exact filter conditions on (o, r);
// the solvers of the reference use the matching (o, r)-signal model. The infinite-horizon
// cross-check uses the textbook model (observations only), whose optimal values are the ones
// the literature reports.
#include <memory>
#include <string>

#include "envs/common/belief.h"
#include "envs/common/env.h"
#include "envs/pomdp/pomdp_file.h"
#include "envs/pomdp/pomdp_solvers.h"

namespace metarl {

// Rewards with more distinct values than this are modelled as Gaussian by the decoders.
constexpr int kPomdpMaxRewardClasses = 32;

class PomdpTask final : public Task {
 public:
  PomdpTask(std::string file, int horizon);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<Env> make_env() const override;
  std::vector<std::unique_ptr<BayesSolver>> make_solvers() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override;
  nlohmann::json to_json() const override;
  const PomdpModel& model() const { return *model_; }
  int horizon() const { return horizon_; }

 private:
  std::string file_;
  int horizon_;
  std::shared_ptr<const PomdpModel> model_;
  std::shared_ptr<const SignalModel> signals_;   // (o, r) signals: what the agent sees
  std::shared_ptr<const SignalModel> textbook_;  // o signals
  TaskSpec spec_;
};

class PomdpEnv final : public Env {
 public:
  // `signals` supplies E[r | s, a] (its `reward`), computed once per task.
  PomdpEnv(const TaskSpec& spec, std::shared_ptr<const PomdpModel> model, std::shared_ptr<const SignalModel> signals)
      : spec_(spec), model_(std::move(model)), signals_(std::move(signals)) {}
  const TaskSpec& spec() const override { return spec_; }
  void reset(Rng& rng, float* obs) override;
  StepResult step(const Action& action, Rng& rng, float* obs) override;
  int t() const override { return t_; }
  std::unique_ptr<Env> clone() const override { return std::make_unique<PomdpEnv>(*this); }
  Eigen::VectorXd hidden_state() const override;  // one-hot over the states
  Eigen::VectorXd expected_rewards() const override;
  int state() const { return state_; }
  void set_state(int state) { state_ = state; }

 private:
  TaskSpec spec_;
  std::shared_ptr<const PomdpModel> model_;
  std::shared_ptr<const SignalModel> signals_;
  int state_ = 0;
  int t_ = 0;
};

class PomdpFilter final : public BeliefFilter {
 public:
  PomdpFilter(TaskSpec spec, std::shared_ptr<const SignalModel> signals)
      : spec_(std::move(spec)), signals_(std::move(signals)) {
    reset();
  }
  void reset() override { belief_ = signals_->start; }
  // Throws metarl::Error if (o, r) is impossible under the model (not a trajectory of this task).
  void update(const Action& action, const float* obs, double reward) override;
  Eigen::VectorXd belief() const override { return belief_; }
  Eigen::VectorXd expected_rewards() const override { return signals_->reward.transpose() * belief_; }
  BeliefLayout layout() const override { return {{BeliefSegment::Kind::Simplex, 0, static_cast<int>(belief_.size())}}; }

 private:
  TaskSpec spec_;
  std::shared_ptr<const SignalModel> signals_;
  Eigen::VectorXd belief_;
};

struct PomdpSolverSettings {
  ExactViLimits exact;
  double hsvi_seconds = 60.0;
  double relative_gap = 5e-4;
  HsviSettings hsvi(int horizon) const {
    HsviSettings hs;
    hs.horizon = horizon;
    hs.max_seconds = hsvi_seconds;
    hs.relative_gap = relative_gap;
    return hs;
  }
};

// The reference: exact finite-horizon value iteration when it fits the limits, otherwise the
// finite-horizon HSVI lower-bound policy (info says which, and why).
class PomdpFiniteHorizonSolver final : public BayesSolver {
 public:
  PomdpFiniteHorizonSolver(TaskSpec spec, std::shared_ptr<const SignalModel> signals, int horizon,
                           PomdpSolverSettings settings = {});
  std::string name() const override { return "finite_horizon"; }
  void solve() override;
  double initial_value() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<PomdpFilter>(spec_, signals_); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  nlohmann::json info() const override;

 private:
  TaskSpec spec_;
  std::shared_ptr<const SignalModel> signals_;
  int horizon_;
  PomdpSolverSettings settings_;
  ExactViResult exact_;
  std::unique_ptr<Hsvi> hsvi_;
};

// HSVI bounds: finite-horizon on the (o, r)-signal model, or infinite-horizon on the textbook
// model (`horizon` 0). initial_value() is the lower bound; info() has both bounds.
class PomdpHsviSolver final : public BayesSolver {
 public:
  PomdpHsviSolver(TaskSpec spec, std::shared_ptr<const SignalModel> filter_model,
                  std::shared_ptr<const SignalModel> solve_model, int horizon, PomdpSolverSettings settings = {});
  std::string name() const override { return horizon_ > 0 ? "finite_horizon_hsvi" : "infinite_horizon_hsvi"; }
  void solve() override;
  double initial_value() const override { return hsvi_->lower(model_->start, horizon_); }
  double upper_bound() const { return hsvi_->upper(model_->start, horizon_); }
  std::unique_ptr<BeliefFilter> make_filter() const override {
    return std::make_unique<PomdpFilter>(spec_, filter_model_);
  }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override { return hsvi_->act(belief, steps_to_go); }
  nlohmann::json info() const override;

 private:
  TaskSpec spec_;
  std::shared_ptr<const SignalModel> filter_model_, model_;
  int horizon_;
  PomdpSolverSettings settings_;
  std::unique_ptr<Hsvi> hsvi_;
};

void register_pomdp_tasks();

}  // namespace metarl

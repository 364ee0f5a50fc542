#include "envs/oracle/oracle.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {
constexpr double kGamma = kPaperDiscount;  // defined once, in env.h
constexpr unsigned kAll = (1U << OracleParams::kArms) - 1;
}  // namespace

OracleTask::OracleTask(OracleParams params) : params_(std::move(params)) {
  spec_.name = "oracle_bandit";
  spec_.id = task_string(to_json());
  spec_.obs_dim = 0;
  spec_.action.discrete = true;
  spec_.action.n = OracleParams::kArms + 1;
  spec_.horizon = params_.horizon;
  spec_.reward_min = 0.1;
  spec_.reward_max = 5.0;
  // Every value OracleParams::reward can take: 0.1 * target from the oracle, 1 or 5 from an arm.
  spec_.reward_likelihood = Likelihood::Categorical;
  for (int k = 1; k <= 9; ++k) spec_.reward_values.push_back(0.1 * k);
  spec_.reward_values.push_back(1.0);
  spec_.reward_values.push_back(5.0);
  for (int a = 1; a <= OracleParams::kArms; ++a) spec_.action_names.push_back("arm-" + std::to_string(a));
  spec_.action_names.push_back("oracle");
}

nlohmann::json OracleTask::to_json() const {
  return {{"name", "oracle_bandit"}, {"targets", params_.targets}, {"horizon", params_.horizon}};
}

std::unique_ptr<Env> OracleTask::make_env() const { return std::make_unique<OracleEnv>(spec_, params_); }

std::vector<std::unique_ptr<BayesSolver>> OracleTask::make_solvers() const {
  std::vector<std::unique_ptr<BayesSolver>> out;
  out.push_back(std::make_unique<OracleSolver>(params_));
  return out;
}

void OracleEnv::reset(Rng& rng, float* /*obs*/) {
  target_ = params_.targets[rng.below(params_.targets.size())];
  t_ = 0;
}

StepResult OracleEnv::step(const Action& action, Rng& /*rng*/, float* /*obs*/) {
  StepResult r;
  ++t_;
  r.reward = OracleParams::reward(target_, action.index);
  r.terminated = t_ >= params_.horizon;  // the horizon is part of the task (method §3.4)
  return r;
}

Eigen::VectorXd OracleEnv::expected_rewards() const {
  Eigen::VectorXd r(OracleParams::kArms + 1);
  for (int a = 0; a <= OracleParams::kArms; ++a) r(a) = OracleParams::reward(target_, a);
  return r;
}

void OracleFilter::reset() {
  b_.setZero();
  for (int k : params_.targets) b_(k - 1) = 1.0 / static_cast<double>(params_.targets.size());
}

void OracleFilter::update(const Action& action, const float* /*obs*/, double reward) {
  // Likelihoods are 0 or 1: keep the targets consistent with the reward and renormalize.
  for (int k = 1; k <= OracleParams::kArms; ++k)
    if (std::abs(OracleParams::reward(k, action.index) - reward) > 1e-6) b_(k - 1) = 0.0;
  const double total = b_.sum();
  if (total <= 0) throw Error("oracle bandit: reward " + std::to_string(reward) + " impossible under the belief");
  b_ /= total;
}

Eigen::VectorXd OracleFilter::expected_rewards() const {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(OracleParams::kArms + 1);
  for (int a = 0; a <= OracleParams::kArms; ++a)
    for (int k = 1; k <= OracleParams::kArms; ++k) r(a) += b_(k - 1) * OracleParams::reward(k, a);
  return r;
}

unsigned OracleSolver::subset_of(const Eigen::VectorXd& belief) {
  unsigned s = 0;
  for (int k = 0; k < OracleParams::kArms; ++k)
    if (belief(k) > 1e-12) s |= 1U << k;
  return s;
}

double OracleSolver::q(unsigned subset, int action, int steps_to_go) const {
  double total = 0;
  int n = 0;
  for (int k = 1; k <= OracleParams::kArms; ++k) {
    if (!(subset & (1U << (k - 1)))) continue;
    ++n;
    // What remains possible after seeing this target's reward for `action`.
    unsigned next = 0;
    for (int j = 1; j <= OracleParams::kArms; ++j)
      if ((subset & (1U << (j - 1))) && OracleParams::reward(j, action) == OracleParams::reward(k, action))
        next |= 1U << (j - 1);
    total += OracleParams::reward(k, action) + kGamma * value(next, steps_to_go - 1);
  }
  return n ? total / n : 0.0;
}

double OracleSolver::value(unsigned subset, int steps_to_go) const {
  if (steps_to_go <= 0 || subset == 0) return 0.0;
  if (v_.empty()) throw Error("OracleSolver: solve() was not called");
  return v_[steps_to_go][subset];
}

void OracleSolver::solve() {
  v_.assign(params_.horizon + 1, std::vector<double>(kAll + 1, 0.0));
  for (int k = 1; k <= params_.horizon; ++k)
    for (unsigned s = 1; s <= kAll; ++s) {
      double best = -1e300;
      for (int a = 0; a <= OracleParams::kArms; ++a) best = std::max(best, q(s, a, k));
      v_[k][s] = best;
    }
}

double OracleSolver::initial_value() const {
  unsigned s = 0;
  for (int k : params_.targets) s |= 1U << (k - 1);
  return value(s, params_.horizon);
}

int OracleSolver::act(const Eigen::VectorXd& belief, int steps_to_go) const {
  const unsigned s = subset_of(belief);
  const int k = std::clamp(steps_to_go, 1, params_.horizon);
  int best = 0;
  double best_q = -1e300;
  for (int a = 0; a <= OracleParams::kArms; ++a) {
    const double v = q(s, a, k);
    if (v > best_q + 1e-12) {
      best_q = v;
      best = a;
    }
  }
  return best;
}

void register_oracle_tasks() {
  TaskFamily family;
  family.name = "oracle_bandit";
  family.help = "11-armed bandit: one of arms 1-10 pays 5 (others 1); arm 11, the oracle, pays 0.1 x target";
  family.params = {{"targets", TaskParam::Type::IntList, nlohmann::json({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}), 1, 10, false,
                    false, "arms the target is drawn from (distinct, within 1..10)"},
                   {"horizon", TaskParam::Type::Int, 6, 1, 1000, false, false, "pulls per episode T"}};
  family.make = [](const nlohmann::json& j) {
    OracleParams p;
    p.targets = j.at("targets").get<std::vector<int>>();
    p.horizon = j.at("horizon").get<int>();
    return std::make_shared<OracleTask>(p);
  };
  register_task_family(family);
  register_task_variant({"oracle", "oracle_bandit()", 24.5});
}

std::unique_ptr<BeliefFilter> OracleTask::make_filter() const { return std::make_unique<OracleFilter>(params_); }

}  // namespace metarl

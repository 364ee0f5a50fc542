// A task's exact belief filter and its Bayes-optimal agent (the reference solver, method §2),
// and metarl.bayes(): what `metarl bayes --json` prints.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "analysis/report/bayes_report.h"
#include "bindings.h"
#include "core/error.h"
#include "envs/common/belief.h"
#include "envs/common/registry.h"

namespace metarl::python {
namespace {

const float* read_obs(const TaskSpec& spec, const FloatArray& obs) {
  if (obs.size() != spec.obs_dim)
    throw Error(spec.id + ": an observation is " + std::to_string(spec.obs_dim) + " numbers (got " +
                std::to_string(obs.size()) + ")");
  return obs.data();
}

py::array_t<double> vector_array(const Eigen::VectorXd& v) { return double_array(v.data(), v.size()); }

// A belief filter with the Python calls; `filter` comes from the task or from a solver.
class PyFilter {
 public:
  PyFilter(std::shared_ptr<const Task> task, std::unique_ptr<BeliefFilter> filter)
      : task_(std::move(task)), filter_(std::move(filter)) {
    filter_->reset();
  }
  const TaskSpec& spec() const { return task_->spec(); }
  void reset(const std::optional<FloatArray>& obs) {
    filter_->reset();
    if (obs) filter_->observe_initial(read_obs(spec(), *obs));
  }
  void update(const py::handle& action, const FloatArray& obs, double reward) {
    filter_->update(to_action(spec(), action, values_), read_obs(spec(), obs), reward);
  }
  const BeliefFilter& filter() const { return *filter_; }

 private:
  std::shared_ptr<const Task> task_;
  std::unique_ptr<BeliefFilter> filter_;
  std::vector<float> values_;
};

// The reference solver, solved once, with its own filter for stepping one episode.
class PyBayesAgent {
 public:
  explicit PyBayesAgent(std::shared_ptr<const Task> task) : task_(std::move(task)) {
    auto solvers = task_->make_solvers();
    if (solvers.empty()) throw Error(task_->spec().id + " has no Bayes-optimal solver");
    solver_ = std::move(solvers.front());
    solve_within_limits(*solver_, task_->spec().id);
    filter_ = std::make_unique<PyFilter>(task_, solver_->make_filter());
  }
  const TaskSpec& spec() const { return task_->spec(); }
  void reset(const std::optional<FloatArray>& obs) {
    filter_->reset(obs);
    t_ = 0;
  }
  py::object act() const { return act_on(filter_->filter().belief(), spec().horizon - t_); }
  py::object act_on(const Eigen::VectorXd& belief, int steps_to_go) const {
    if (steps_to_go < 1 || steps_to_go > spec().horizon)
      throw Error(spec().id + ": steps_to_go must be in [1, " + std::to_string(spec().horizon) + "]");
    if (spec().action.discrete) return py::int_(solver_->act(belief, steps_to_go));
    std::vector<float> a(static_cast<size_t>(spec().action.dim()));
    solver_->act_continuous(belief, steps_to_go, a.data());
    return float_array(a.data(), {spec().action.dim()});
  }
  void update(const py::handle& action, const FloatArray& obs, double reward) {
    filter_->update(action, obs, reward);
    ++t_;
  }
  const BayesSolver& solver() const { return *solver_; }
  const PyFilter& filter() const { return *filter_; }

 private:
  std::shared_ptr<const Task> task_;
  std::unique_ptr<BayesSolver> solver_;
  std::unique_ptr<PyFilter> filter_;
  int t_ = 0;
};

}  // namespace

void bind_bayes(py::module_& m) {
  py::class_<PyFilter>(m, "BeliefFilter", "The exact Bayes filter of a task's hidden state given what the agent sees")
      .def("reset", &PyFilter::reset, py::arg("obs") = py::none(), "Back to the prior; obs: o_0 (the cart reads it)")
      .def("update", &PyFilter::update, py::arg("action"), py::arg("obs"), py::arg("reward"),
           "Folds in one transition: the action taken, the observation it produced, its reward")
      .def_property_readonly("belief", [](const PyFilter& f) { return vector_array(f.filter().belief()); })
      .def_property_readonly("expected_rewards",
                             [](const PyFilter& f) { return vector_array(f.filter().expected_rewards()); });
  py::class_<PyBayesAgent>(m, "BayesAgent", "A task's Bayes-optimal agent: its reference solver, solved")
      .def(py::init([](const std::string& task) { return std::make_unique<PyBayesAgent>(make_task(task)); }),
           py::arg("task"))
      .def("reset", &PyBayesAgent::reset, py::arg("obs") = py::none(), "Starts an episode; obs: o_0")
      .def("act", &PyBayesAgent::act, "The Bayes-optimal action at the current belief and steps to go")
      .def("act_on", &PyBayesAgent::act_on, py::arg("belief"), py::arg("steps_to_go"))
      .def("update", &PyBayesAgent::update, py::arg("action"), py::arg("obs"), py::arg("reward"))
      .def_property_readonly("belief", [](const PyBayesAgent& a) { return vector_array(a.filter().filter().belief()); })
      .def_property_readonly(
          "value", [](const PyBayesAgent& a) { return a.solver().initial_value(); },
          "Discounted value at the initial belief with the full horizon to go")
      .def_property_readonly("expected_return",
                             [](const PyBayesAgent& a) -> py::object {
                               const auto r = a.solver().expected_episode_return();
                               return r ? py::object(py::float_(*r)) : py::object(py::none());
                             })
      .def_property_readonly("solver", [](const PyBayesAgent& a) { return a.solver().name(); })
      .def_property_readonly("info", [](const PyBayesAgent& a) { return to_python(a.solver().info()); });
  m.def(
      "make_filter",
      [](const std::string& task) {
        auto t = make_task(task);
        auto filter = t->make_filter();
        return PyFilter(t, std::move(filter));
      },
      py::arg("task"));
  m.def(
      "bayes",
      [](const std::string& task, int64_t episodes, uint64_t seed) {
        if (episodes < 1) throw Error("bayes: episodes must be at least 1");
        nlohmann::json report;
        {
          py::gil_scoped_release release;  // solving and the Monte Carlo can take a while
          report = bayes_report(*make_task(task), episodes, seed);
        }
        return to_python(report);
      },
      py::arg("task"), py::arg("episodes") = 20000, py::arg("seed") = 1,
      "What `metarl bayes --task TASK --episodes N --seed S --json` prints, as a dict");
}

}  // namespace metarl::python

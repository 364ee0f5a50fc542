// metarl.make / make_vec / tasks: one env with Gymnasium's reset/step shape, and N envs
// stepped in lockstep into numpy arrays (the VecEnv the trainer uses).
#include <pybind11/stl.h>

#include <random>

#include "bindings.h"
#include "core/error.h"
#include "envs/common/registry.h"
#include "envs/common/vec_env.h"

namespace metarl::python {
namespace {

nlohmann::json spec_json(const TaskSpec& s) {
  nlohmann::json action = {{"discrete", s.action.discrete}, {"dim", s.action.dim()}};
  if (s.action.discrete)
    action["n"] = s.action.n;
  else
    action.update({{"low", s.action.low}, {"high", s.action.high}});
  return {{"name", s.name},
          {"id", s.id},
          {"obs_dim", s.obs_dim},
          {"obs_low", s.obs_low},
          {"obs_high", s.obs_high},
          {"action", action},
          {"action_names", s.action_names},
          {"horizon", s.horizon},
          {"discount", s.discount},
          {"reward_min", s.reward_min},
          {"reward_max", s.reward_max},
          {"input_dim", s.input_dim()}};
}

// Gymnasium's rule: a seed starts a new stream; None keeps the current one (fresh entropy at
// the first reset).
uint64_t entropy_seed() { return (static_cast<uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}(); }

}  // namespace

// A discrete action from Python: an int or a numpy integer (a bool, a float, even 2.0, a
// string is a TypeError, as Gymnasium's Discrete.contains refuses them); the range is
// check_action's, in C++, for the CLI and Python alike.
int discrete_action(const TaskSpec& spec, const py::handle& a) {
  const bool integer = (py::isinstance<py::int_>(a) && !py::isinstance<py::bool_>(a)) ||
                       (py::isinstance<py::array>(a) && py::array::ensure(a).ndim() == 0 &&
                        py::array::ensure(a).dtype().kind() == 'i') ||
                       py::isinstance(a, py::module_::import("numpy").attr("integer"));
  if (!integer)
    throw py::type_error(spec.id + ": a discrete action is an integer in [0, " + std::to_string(spec.action.n) +
                         "), got " + py::repr(a).cast<std::string>() + " (" +
                         py::str(a.get_type().attr("__name__")).cast<std::string>() + ")");
  const auto value = a.attr("__int__")().cast<long long>();
  if (value < 0 || value >= spec.action.n)
    throw Error(spec.id + ": action " + std::to_string(value) + " is not in [0, " + std::to_string(spec.action.n) +
                ")");
  return static_cast<int>(value);
}

Action to_action(const TaskSpec& spec, const py::handle& a, std::vector<float>& values) {
  if (spec.action.discrete) return {discrete_action(spec, a), nullptr};
  if (py::isinstance<py::str>(a) || py::isinstance<py::bytes>(a))
    throw py::type_error(spec.id + ": a box action is " + std::to_string(spec.action.dim()) + " numbers, got a string");
  py::array array;
  try {
    array = FloatArray::ensure(a);
  } catch (const py::error_already_set&) {
  }
  if (!array)
    throw py::type_error(spec.id + ": a box action is " + std::to_string(spec.action.dim()) + " numbers, got " +
                         py::repr(a).cast<std::string>());
  if (array.size() != spec.action.dim())
    throw Error(spec.id + ": a box action is " + std::to_string(spec.action.dim()) + " numbers, got " +
                std::to_string(array.size()));
  const auto* data = static_cast<const float*>(array.data());
  values.assign(data, data + array.size());
  const Action action{0, values.data()};
  check_action(spec, action);
  return action;
}

namespace {

class PyEnv {
 public:
  explicit PyEnv(std::shared_ptr<const Task> task) : task_(std::move(task)), env_(task_->make_env()) {
    obs_.resize(static_cast<size_t>(spec().obs_dim));
  }
  const TaskSpec& spec() const { return task_->spec(); }
  std::shared_ptr<const Task> task() const { return task_; }

  py::tuple reset(std::optional<uint64_t> seed) {
    if (seed || !seeded_) rng_ = Rng(seed ? *seed : entropy_seed(), "python_env", 0);
    seeded_ = true;
    env_->reset(rng_, obs_.data());
    done_ = false;
    return py::make_tuple(obs(), info());
  }

  py::tuple step(const py::handle& a) {
    if (!seeded_ || done_) throw Error(spec().id + ": the episode has ended (or not begun): call reset()");
    const StepResult r = env_->step(to_action(spec(), a, action_values_), rng_, obs_.data());
    done_ = r.terminated || r.truncated;
    return py::make_tuple(obs(), r.reward, r.terminated, r.truncated, info());
  }

 private:
  py::array_t<float> obs() const { return float_array(obs_.data(), {spec().obs_dim}); }
  py::dict info() const {
    const Eigen::VectorXd hidden = env_->hidden_state();
    py::dict d;
    d["t"] = env_->t();
    d["hidden_state"] = double_array(hidden.data(), hidden.size());  // for analysis: the agent never sees it
    return d;
  }

  std::shared_ptr<const Task> task_;
  std::unique_ptr<Env> env_;
  Rng rng_;
  bool seeded_ = false, done_ = true;
  std::vector<float> obs_, action_values_;
};

class PyVecEnv {
 public:
  PyVecEnv(std::shared_ptr<const Task> task, int num_envs, uint64_t seed, bool autoreset)
      : task_(std::move(task)), num_envs_(num_envs), autoreset_(autoreset) {
    if (num_envs < 1) throw Error("make_vec: num_envs must be at least 1 (got " + std::to_string(num_envs) + ")");
    make(seed);
  }
  const TaskSpec& spec() const { return task_->spec(); }
  int size() const { return num_envs_; }
  bool autoreset() const { return autoreset_; }

  py::tuple reset(std::optional<uint64_t> seed) {
    if (seed) make(*seed);
    vec_->reset_all();
    return py::make_tuple(obs(), info());
  }

  py::tuple step(const py::handle& actions) {
    if (autoreset_) return step_autoreset(actions);
    if (vec_->num_active() == 0) throw Error(spec().id + ": every env's episode has ended: call reset()");
    read_actions(actions);
    vec_->step(batch_);
    return py::make_tuple(obs(), float_array(vec_->rewards(), {num_envs_}), flags(vec_->terminated()),
                          flags(vec_->truncated()), info());
  }

 private:
  void make(uint64_t seed) {
    vec_ = std::make_unique<VecEnv>(*task_, num_envs_, seed, "python_vec");
    batch_ = vec_->make_actions();
  }
  // Gymnasium's next-step autoreset: an env whose episode ended at the previous step is reset
  // by this one (its action ignored) and reports its first observation, reward 0 and neither
  // flag; the others step.
  py::tuple step_autoreset(const py::handle& actions) {
    read_actions(actions);  // checks the envs that step
    const std::vector<uint8_t> stepped(vec_->active(), vec_->active() + num_envs_);
    if (vec_->num_active() > 0) vec_->step(batch_);
    py::array_t<float> rewards(num_envs_);
    py::array_t<bool> terminated(num_envs_), truncated(num_envs_);
    for (int i = 0; i < num_envs_; ++i) {
      rewards.mutable_data()[i] = stepped[i] ? vec_->rewards()[i] : 0.0F;
      terminated.mutable_data()[i] = stepped[i] && vec_->terminated()[i] != 0;
      truncated.mutable_data()[i] = stepped[i] && vec_->truncated()[i] != 0;
      if (!stepped[i]) vec_->reset_one(i);
    }
    return py::make_tuple(obs(), rewards, terminated, truncated, info());
  }
  void read_actions(const py::handle& actions) {
    const int dim = spec().action.dim();
    if (spec().action.discrete) {
      // Integers only: forcing floats or strings to int would truncate 2.9 to 2 in silence.
      const py::array given = py::array::ensure(actions);
      if (!given || (given.dtype().kind() != 'i' && given.dtype().kind() != 'u'))
        throw py::type_error(spec().id + ": step needs one integer action per env (" + std::to_string(num_envs_) +
                             "), got " +
                             (given ? "an array of dtype " + py::str(given.dtype()).cast<std::string>()
                                    : py::repr(actions).cast<std::string>()));
      const auto a = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(given);
      if (a.size() != num_envs_)
        throw Error(spec().id + ": step needs one action per env (" + std::to_string(num_envs_) + ")");
      for (int i = 0; i < num_envs_; ++i) {
        const int64_t v = a.data()[i];
        batch_.index[i] = v < 0 || v >= spec().action.n ? -1 : static_cast<int>(v);  // -1: check_action names it
        if (vec_->active()[i] && batch_.index[i] < 0)
          throw Error(spec().id + ": env " + std::to_string(i) + "'s action " + std::to_string(v) + " is not in [0, " +
                      std::to_string(spec().action.n) + ")");
      }
      return;
    }
    if (py::isinstance<py::str>(actions))
      throw py::type_error(spec().id + ": step needs [num_envs, " + std::to_string(dim) + "] numbers, got a string");
    const auto a = FloatArray::ensure(actions);
    if (!a || a.size() != static_cast<py::ssize_t>(num_envs_) * dim)
      throw Error(spec().id + ": step needs [num_envs, " + std::to_string(dim) + "] action values");
    std::copy(a.data(), a.data() + a.size(), batch_.values.begin());
  }
  py::array_t<float> obs() const {
    const int d = spec().obs_dim, D = vec_->input_dim();
    py::array_t<float> out({num_envs_, d});
    float* dst = out.mutable_data();  // raw rows: obs_dim may be 0 (the bandits see no observation)
    for (int i = 0; i < num_envs_; ++i)
      std::copy_n(vec_->inputs() + static_cast<size_t>(i) * D, d, dst + static_cast<size_t>(i) * d);
    return out;
  }
  py::array_t<bool> flags(const uint8_t* f) const {
    py::array_t<bool> out(num_envs_);
    for (int i = 0; i < num_envs_; ++i) out.mutable_data()[i] = f[i] != 0;
    return out;
  }
  py::dict info() const {
    py::dict d;
    d["t"] = vec_->t();
    d["inputs"] = float_array(vec_->inputs(), {num_envs_, vec_->input_dim()});  // x_t, what a policy reads
    d["active"] = flags(vec_->active());
    return d;
  }

  std::shared_ptr<const Task> task_;
  int num_envs_;
  bool autoreset_;
  std::unique_ptr<VecEnv> vec_;
  ActionBatch batch_;
};

}  // namespace

void bind_tasks(py::module_& m) {
  // reset(seed=None, options=None), the spaces and the rest of Gymnasium's surface are added in
  // Python (gym_api.py) over _reset; dynamic_attr lets them keep per-env state.
  py::class_<PyEnv>(m, "Env", "One env of a task: a new hidden task sample at every reset (Gymnasium's shape)",
                    py::dynamic_attr())
      .def("_reset", &PyEnv::reset, py::arg("seed") = py::none(),
           "-> (obs, info). A seed starts a new stream; None continues it (fresh entropy the first time)")
      .def("step", &PyEnv::step, py::arg("action"),
           "-> (obs, reward, terminated, truncated, info). The horizon ends the episode (terminated)")
      .def_property_readonly("spec", [](const PyEnv& e) { return to_python(spec_json(e.spec())); })
      .def_property_readonly("id", [](const PyEnv& e) { return e.spec().id; })
      .def("__repr__", [](const PyEnv& e) { return "<metarl.Env " + e.spec().id + ">"; });
  py::class_<PyVecEnv>(m, "VecEnv",
                       "N envs of a task stepped in lockstep: one episode each between resets, or (autoreset) "
                       "each env reset at the step after its episode ends, as Gymnasium's next-step autoreset",
                       py::dynamic_attr())
      .def("_reset", &PyVecEnv::reset, py::arg("seed") = py::none(),
           "-> (obs [N, obs_dim], info). A seed restarts every env's stream")
      .def("step", &PyVecEnv::step, py::arg("actions"),
           "-> (obs, rewards [N], terminated [N], truncated [N], info); without autoreset, envs already ended "
           "are not stepped")
      .def_property_readonly("num_envs", &PyVecEnv::size)
      .def_property_readonly("autoreset", &PyVecEnv::autoreset)
      .def_property_readonly("spec", [](const PyVecEnv& e) { return to_python(spec_json(e.spec())); })
      .def("__len__", &PyVecEnv::size);
  m.def(
      "make", [](const std::string& task) { return PyEnv(make_task(task)); }, py::arg("task"),
      "An env of a variant id ('tiger_s08') or task string ('tiger(accuracy=0.7)')");
  m.def(
      "make_vec",
      [](const std::string& task, int num_envs, uint64_t seed, bool autoreset) {
        return PyVecEnv(make_task(task), num_envs, seed, autoreset);
      },
      py::arg("task"), py::arg("num_envs"), py::arg("seed") = 1, py::arg("autoreset") = false,
      "num_envs envs of a task; env i draws from stream_seed(seed, 'python_vec', i). autoreset: Gymnasium's "
      "next-step autoreset (default off: each env plays one episode between resets)");
  m.def(
      "tasks",
      [] {
        py::dict out;
        for (const TaskVariant& v : task_variants()) out[py::str(v.id)] = v.task_string;
        return out;
      },
      "The variant ids and their task strings");
  m.def(
      "spec", [](const std::string& task) { return to_python(spec_json(make_task(task)->spec())); }, py::arg("task"));
}

}  // namespace metarl::python

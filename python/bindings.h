#pragma once
// The Python module `metarl` (pybind11): one file per part, each adding its classes and
// functions to the module. No LibTorch header is included here (policies come through
// policy/run_policy.h), so these files compile quickly.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <vector>

#include "envs/common/env.h"

namespace metarl::python {

namespace py = pybind11;

void bind_tasks(py::module_& m);     // make, make_vec, tasks, Env, VecEnv, spec dicts
void bind_bayes(py::module_& m);     // make_filter, BeliefFilter, BayesAgent, bayes()
void bind_policies(py::module_& m);  // load_policy, Policy

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// A Python action as metarl's, checked against the task: an int in [0, n) (discrete), or
// dim() numbers (box), copied into `values`, which the Action then points at.
Action to_action(const TaskSpec& spec, const py::handle& action, std::vector<float>& values);

// JSON as Python objects (dict, list, float, ...), through Python's own json module.
inline py::object to_python(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

// A float32 numpy array of `shape` holding a copy of `data`.
inline py::array_t<float> float_array(const float* data, std::vector<py::ssize_t> shape) {
  py::array_t<float> out(shape);
  std::copy(data, data + out.size(), out.mutable_data());
  return out;
}

inline py::array_t<double> double_array(const double* data, py::ssize_t n) {
  py::array_t<double> out(n);
  std::copy(data, data + n, out.mutable_data());
  return out;
}

}  // namespace metarl::python

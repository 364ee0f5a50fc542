// metarl.load_policy: a trained run's policy, from one of its checkpoints, to act from Python.
#include <pybind11/stl.h>

#include "agents/policy/run_policy.h"
#include "bindings.h"
#include "core/error.h"

namespace metarl::python {
namespace {

class PyPolicy {
 public:
  PyPolicy(const std::string& run_dir, const std::string& checkpoint, uint64_t seed)
      : policy_(run_dir, checkpoint, seed) {}
  RunPolicy& policy() { return policy_; }
  const RunPolicy& policy() const { return policy_; }

  // inputs: [batch, input_dim] (or [input_dim] for a batch of one) -> outputs of the same rank.
  py::array_t<float> step(const FloatArray& inputs) {
    const bool single = inputs.ndim() == 1;
    const int D = policy_.input_dim();
    if ((single && inputs.shape(0) != D) || (!single && (inputs.ndim() != 2 || inputs.shape(1) != D)))
      throw Error("policy step: inputs must be [batch, " + std::to_string(D) + "] (x_t = o_t, a_{t-1}, r_{t-1})");
    const int batch = single ? 1 : static_cast<int>(inputs.shape(0));
    if (batch != policy_.batch())
      throw Error("policy step: " + std::to_string(batch) + " input rows for a batch of " +
                  std::to_string(policy_.batch()) + " (call reset(batch) first)");
    const std::vector<float>& out = policy_.step(inputs.data());
    if (single) return float_array(out.data(), {policy_.output_dim()});
    return float_array(out.data(), {batch, policy_.output_dim()});
  }

  py::object sample(bool greedy) {
    const int n = policy_.batch(), dim = policy_.output_dim();
    if (policy_.continuous()) {
      std::vector<float> values(static_cast<size_t>(n) * dim);
      policy_.sample(greedy, nullptr, values.data());
      return float_array(values.data(), {n, dim});
    }
    py::array_t<int> indices(n);
    policy_.sample(greedy, indices.mutable_data(), nullptr);
    return indices;
  }

 private:
  RunPolicy policy_;
};

}  // namespace

void bind_policies(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy",
                       "A trained run's policy: feed each step's network inputs x_t = (o_t, a_{t-1} one-hot "
                       "or values, r_{t-1}) for a batch of envs; the recurrent state is carried inside")
      .def(
          "reset", [](PyPolicy& p, int batch) { p.policy().reset(batch); }, py::arg("batch") = 1,
          "Starts `batch` episodes from the agent's initial recurrent state")
      .def("step", &PyPolicy::step, py::arg("inputs"),
           "inputs [batch, input_dim] -> logits (discrete) or Gaussian means [batch, output_dim]")
      .def("sample", &PyPolicy::sample, py::arg("greedy") = false,
           "Actions from the last step's outputs: [batch] indices, or [batch, dim] values")
      .def(
          "act",
          [](PyPolicy& p, const FloatArray& inputs, bool greedy) {
            p.step(inputs);
            return p.sample(greedy);
          },
          py::arg("inputs"), py::arg("greedy") = false, "step, then sample")
      .def_property(
          "state",
          [](const PyPolicy& p) {
            return float_array(p.policy().state().data(), {p.policy().batch(), p.policy().hidden_size()});
          },
          [](PyPolicy& p, const FloatArray& s) {
            if (s.size() != static_cast<py::ssize_t>(p.policy().batch()) * p.policy().hidden_size())
              throw Error("policy state: expected [" + std::to_string(p.policy().batch()) + ", " +
                          std::to_string(p.policy().hidden_size()) + "] values");
            p.policy().set_state(s.data());
          },
          "The recurrent states [batch, hidden_size]")
      .def_property_readonly("kind", [](const PyPolicy& p) { return p.policy().kind(); })
      .def_property_readonly("task", [](const PyPolicy& p) { return p.policy().spec().id; })
      .def_property_readonly("checkpoint", [](const PyPolicy& p) { return p.policy().checkpoint().string(); })
      .def_property_readonly("update", [](const PyPolicy& p) { return p.policy().update(); })
      .def_property_readonly("continuous", [](const PyPolicy& p) { return p.policy().continuous(); })
      .def_property_readonly("input_dim", [](const PyPolicy& p) { return p.policy().input_dim(); })
      .def_property_readonly("output_dim", [](const PyPolicy& p) { return p.policy().output_dim(); })
      .def_property_readonly("hidden_size", [](const PyPolicy& p) { return p.policy().hidden_size(); })
      .def_property_readonly("log_std", [](const PyPolicy& p) { return p.policy().log_std(); })
      .def_property_readonly("batch", [](const PyPolicy& p) { return p.policy().batch(); });
  m.def(
      "load_policy",
      [](const std::string& run, const std::string& checkpoint, uint64_t seed) {
        return std::make_unique<PyPolicy>(run, checkpoint, seed);
      },
      py::arg("run"), py::arg("checkpoint") = "final", py::arg("seed") = 1,
      "A run directory's policy at checkpoint untrained | final | update_N | PATH; actions sampled with `seed`");
}

}  // namespace metarl::python

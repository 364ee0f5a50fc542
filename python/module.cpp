// `import metarl`: the tasks, their exact belief filters and Bayes-optimal agents, and trained
// runs' policies, from Python. docs/python.md documents it.
#include <pybind11/eval.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "core/error.h"
#include "gym_api_source.h"  // generated from gym_api.py
#include "metarl_version.h"  // generated: METARL_VERSION, METARL_GIT_COMMIT

PYBIND11_MODULE(metarl, m) {
  namespace py = pybind11;
  m.doc() = "metarl: POMDP task families, their exact Bayes-optimal agents, and trained meta-RL policies";
  m.attr("__version__") = METARL_VERSION;
  m.attr("__commit__") = METARL_GIT_COMMIT;
  // metarl's own errors (bad task strings, missing runs, ...) arrive as ValueError.
  py::register_exception<metarl::Error>(m, "Error", PyExc_ValueError);
  // A value of the wrong type that pybind could not convert is the caller's TypeError, as
  // Python's own functions raise, not a RuntimeError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::cast_error& e) {
      PyErr_SetString(PyExc_TypeError, (std::string("metarl: wrong type: ") + e.what()).c_str());
    }
  });
  metarl::python::bind_tasks(m);
  metarl::python::bind_bayes(m);
  metarl::python::bind_policies(m);
  py::exec(kGymApiSource, m.attr("__dict__"));  // spaces, reset(seed, options), close(), ...
}

#pragma once
/// \file py_common.hpp
/// What the binding files of the Python module share (python/src/bind_*.cpp): the Python-side
/// System (a validated system file and the model built from it), the Controller holder that
/// simulate() runs without the interpreter in the loop, argument checks that raise ValueError
/// naming the argument, and YAML/JSON <-> Python conversions.
///
/// Conventions of the whole module (python/magmas/__init__.py repeats them for users): SI units,
/// radians; q = [theta (n, rad); delta (m, modal)], qd likewise, u = [tau (n, N m); lambda (k, N)];
/// vectors are 1-D float64 numpy arrays, matrices 2-D, time series (samples, size).
/// Errors: magmas::InputError (bad input: a key, a file, a size) -> ValueError with the library's
/// message; magmas::NumericalError -> magmas.NumericalError (a RuntimeError); solver failures are
/// never exceptions but a `status` and a `message` in the result, as in C++.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>

#include "magmas/io/system_file.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::python {

namespace py = pybind11;

/// magmas.System: immutable. Every object made from it (controllers, plans) shares `model`, so
/// the model outlives them whatever Python frees first.
struct System {
  std::shared_ptr<const io::SystemFile> file;  ///< validated system and the `control:` gains
  std::shared_ptr<const MagmasModel> model;    ///< built from file->system
  std::string source;                          ///< the YAML path, or "<dict>"
  /// The buffers of System.dynamics (sized once from the model; used under the GIL only, so never
  /// by two calls at once). Shared by the copies of this System, which share the model.
  std::shared_ptr<MagmasData<double>> workspace;

  const SystemConfig& config() const { return file->system; }
  const control::ControlGains& gains() const { return file->gains; }

  /// From a validated system file (builds the model; throws InputError as MagmasModel::build).
  static System make(io::SystemFile f, std::string source);
};

/// magmas.Controller: a feedback law bound from C++ (the paper's controllers, the MPCs).
/// Stateful: step() and simulate() advance it (an MPC's warm start, a reference's time).
/// bind_simulation registers it (holder std::shared_ptr<Controller>) with step(t, q, qd,
/// theta_ar=None) -> magmas.Command calling impl->compute; subclasses add their diagnostics.
/// A binding file makes one with make_shared<Controller>() (or a subclass holding typed
/// access for its Python methods), sets `impl` and `model`, and puts in `keep_alive` whatever
/// `impl` refers to (a problem, a task) so that it lives as long as the controller.
struct Controller {
  virtual ~Controller() = default;
  std::shared_ptr<const MagmasModel> model;
  std::shared_ptr<sim::Controller> impl;
  std::shared_ptr<const void> keep_alive;
  /// True when impl calls back into Python (a Python reference): simulate() then keeps the GIL.
  bool calls_python = false;
  std::string name;  ///< "proposed", "rti", ... (for repr and messages)
  /// The last command of step(), given to the next compute() as the simulator does (empty: zero).
  sim::Command last_command;
};

/// The state a controller sees at time t (s): q, qd (nq,) checked (naming `q<suffix>`, ...), theta_ar (k,)
/// rad, or for None every robot aligned with the load (thrust normal to it) (bind_simulation.cpp).
sim::SimState controller_state(const MagmasModel& model, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                               const std::optional<Eigen::VectorXd>& theta_ar, const std::string& suffix = "");

/// Raises ValueError (through InputError) unless `v` has `size` entries, all finite:
/// "NAME: expected SIZE values (WHAT), got N".
void check_vector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index size, const std::string& name,
                  const std::string& what);

/// A Python dict / list / scalar tree as YAML text (for System.from_dict and task dicts, so that
/// the YAML readers validate them: one validation for files and dicts). Keys must be strings;
/// values numbers, strings, booleans, None, lists or dicts (numpy scalars and 1-D arrays too).
/// Throws InputError naming the key path of anything else.
std::string python_to_yaml(const py::handle& tree, const std::string& what);

/// A message of the YAML reader about the text of python_to_yaml, rewritten for a dict: the
/// "<source>:LINE: " prefix (the line of generated text means nothing to the user) removed.
std::string dict_message(const std::string& message, const std::string& source);

/// The gains of the paper's controllers as a dict with the keys of a system file's `control:` block.
py::dict gains_dict(const control::ControlGains& gains);

/// A JSON value as Python objects (dict, list, float, int, str, bool, None).
py::object json_to_python(const nlohmann::json& j);

/// Registration of each binding file, called by PYBIND11_MODULE (module.cpp) in this order.
void bind_system(py::module_& m);          // bind_system.cpp: System, Dynamics
void bind_simulation(py::module_& m);      // bind_simulation.cpp: simulate, Controller, Command
void bind_control(py::module_& m);         // bind_control.cpp: paper controllers, controllability
void bind_identification(py::module_& m);  // bind_identification.cpp: identify
void bind_design(py::module_& m);          // bind_design.cpp: attach
void bind_ocp(py::module_& m);             // bind_ocp.cpp: plan, linear MPC, nmpc, rti
void bind_sweep(py::module_& m);           // bind_sweep.cpp: robustness sweeps

}  // namespace magmas::python

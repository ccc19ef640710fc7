// The paper's controllers (Sec. IV: workspace control (12), thrust feedforward (15), LQR vibration
// suppression (19), the PD baseline of [18]) as magmas.PaperController, the vibration LQR (16)-(19),
// and the controllability analysis of Theorem 1 (System.controllability).
#include <yaml-cpp/yaml.h>

#include "magmas/control/controllability.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/core/error.hpp"
#include "py_common.hpp"
#include "studies/paper_study.hpp"

namespace magmas::python {

namespace {

control::PaperController kind_of(const std::string& kind) {
  for (auto c : {control::PaperController::kProposed, control::PaperController::kFeedforwardOnly,
                 control::PaperController::kPdBaseline})
    if (kind == control::short_name(c)) return c;
  throw InputError("kind: expected 'proposed', 'feedforward' or 'pd', got '" + kind + "'");
}

/// The gains of `system` with the entries of `overrides` (keys of the `control:` block) replaced.
control::ControlGains gains_with(const System& system, const py::object& overrides) {
  control::ControlGains g = system.gains();
  if (overrides.is_none()) return g;
  if (!py::isinstance<py::dict>(overrides)) throw InputError("gains: expected a dict of the `control:` keys");
  // One validation: the system file's reader, on the system's text with a `control:` block merged in.
  py::dict control = gains_dict(g);
  for (const auto& [key, value] : overrides.cast<py::dict>()) {
    const std::string k = py::str(key);
    if (!control.contains(key)) {
      throw InputError("gains: unknown key '" + k + "' (expected one of the `control:` block: Ke, De, attitude_gain, "
                       "lqr_q_velocity, lqr_q_deflection, lqr_r_thrust, nominal_pose, elbow, null_space_damping)");
    }
    control[key] = value;
  }
  // One validation: the system file's reader, on the system's own text with this `control:` block.
  YAML::Node doc = YAML::Load(io::system_file_text(*system.file));
  doc["control"] = YAML::Load(python_to_yaml(control, "gains"));
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out.SetSeqFormat(YAML::Flow);
  out << doc;
  const std::string source = "<gains>";
  try {
    return io::parse_system_file(out.c_str(), source).gains;
  } catch (const InputError& e) {
    throw InputError("gains: " + dict_message(e.what(), source));
  }
}

/// magmas.PaperController: one of the paper's three controllers on a reference xi_d(t).
struct PaperControllerPy : Controller {
  std::shared_ptr<control::PaperMagmasController> paper;
  control::PaperMagmasController::Reference reference;
  control::ControlGains gains;
};

std::shared_ptr<PaperControllerPy> make_paper_controller(const System& system, const std::string& kind,
                                                         const py::object& gains, const py::object& reference,
                                                         double amplitude) {
  auto c = std::make_shared<PaperControllerPy>();
  c->gains = gains_with(system, gains);
  c->model = system.model;
  c->name = kind;
  if (reference.is_none()) {
    if (!(amplitude >= 0.0)) throw InputError("amplitude: expected >= 0, got " + std::to_string(amplitude));
    c->reference = control::EightShapedTrajectory(c->gains.nominal_pose, amplitude);
  } else if (py::isinstance<py::function>(reference)) {
    // A Python reference f(t) -> (pose, velocity, acceleration), each (3,): called at every tick.
    py::function f = reference.cast<py::function>();
    c->reference = [f](double t) {
      py::gil_scoped_acquire gil;
      const py::object r = f(t);
      if (!py::isinstance<py::tuple>(r) && !py::isinstance<py::list>(r))
        throw InputError("reference: expected f(t) to return (pose, velocity, acceleration), each of 3 values");
      const py::sequence s = r.cast<py::sequence>();
      if (s.size() != 3) throw InputError("reference: expected (pose, velocity, acceleration), got " +
                                          std::to_string(s.size()) + " items");
      control::PoseReference p;
      const char* names[3] = {"pose", "velocity", "acceleration"};
      Eigen::Vector3d* out[3] = {&p.pose, &p.velocity, &p.acceleration};
      for (int i = 0; i < 3; ++i) {
        const Eigen::VectorXd v = py::cast<Eigen::VectorXd>(s[static_cast<std::size_t>(i)]);
        check_vector(v, 3, std::string("reference ") + names[i], "x, y (m), angle (rad) or their rates");
        *out[i] = v;
      }
      return p;
    };
    c->calls_python = true;
  } else {
    throw InputError("reference: expected None (the paper's eight-shaped trajectory) or a callable f(t) -> "
                     "(pose, velocity, acceleration)");
  }
  c->paper = std::make_shared<control::PaperMagmasController>(*system.model, c->gains, kind_of(kind), c->reference);
  c->impl = c->paper;
  return c;
}

py::dict theorem(const control::TheoremCondition& t) {
  py::dict d;
  d["satisfied"] = t.satisfied;
  d["value"] = t.value;
  return d;
}

std::vector<double> theta_list(const py::object& theta_rel) {
  if (theta_rel.is_none()) return {0.0};
  if (py::isinstance<py::float_>(theta_rel) || py::isinstance<py::int_>(theta_rel)) return {theta_rel.cast<double>()};
  return theta_rel.cast<std::vector<double>>();
}

}  // namespace

void bind_control(py::module_& m) {
  py::class_<PaperControllerPy, Controller, std::shared_ptr<PaperControllerPy>>(m, "PaperController", R"doc(
One of the paper's controllers (Sec. IV) tracking an end-effector reference xi_d(t) = (x, y, theta):
  'proposed'    workspace control (12) + LQR vibration suppression (19),
  'feedforward' workspace control (12) + gravity-deflection feedforward (15),
  'pd'          the PD control of [18] + feedforward (15).
Needs n >= 3, m >= 1, k >= 1 (ValueError otherwise).)doc")
      .def(py::init(&make_paper_controller), py::arg("system"), py::arg("kind") = "proposed",
           py::arg("gains") = py::none(), py::arg("reference") = py::none(), py::arg("amplitude") = 1.0, R"doc(
system: a magmas.System. gains: a dict overriding keys of the system's `control:` block (Ke, De,
attitude_gain, lqr_q_velocity, lqr_q_deflection, lqr_r_thrust, nominal_pose, elbow,
null_space_damping). reference: None for the paper's eight-shaped trajectory about
gains['nominal_pose'] (offsets scaled by `amplitude`), or a callable f(t) -> (pose, velocity,
acceleration), each (3,) in m, m, rad (and their rates), called at every tick.)doc")
      .def_property_readonly(
          "kind", [](const PaperControllerPy& c) { return std::string(control::short_name(c.paper->which())); },
          "'proposed', 'feedforward' or 'pd'")
      .def_property_readonly("lqr_gain", [](const PaperControllerPy& c) { return c.paper->lqr_gain(); },
                             "(k, 2m) K of (19), on x = [delta' ; delta - delta_e]")
      .def_property_readonly("gains", [](const PaperControllerPy& c) { return gains_dict(c.gains); },
                             "the gains in use (the system's `control:` block with the overrides), as a dict")
      .def("reference", [](const PaperControllerPy& c, double t) {
        const control::PoseReference r = c.reference(t);
        return py::make_tuple(r.pose, r.velocity, r.acceleration);
      }, py::arg("t"), "(pose, velocity, acceleration) of xi_d at t s, each (3,)")
      .def_property_readonly("diagnostics", [](const PaperControllerPy& c) {
        const auto& d = c.paper->diagnostics();
        py::dict out;
        out["xi"] = d.xi;
        out["xi_d"] = d.xi_d;
        out["error"] = d.error;
        out["lambda_ff"] = d.lambda_ff;
        out["delta_e"] = d.delta_e;
        return out;
      }, "of the last step: xi, xi_d, error = xi - xi_d (3,), lambda_ff (k,) N, delta_e (m,)")
      .def("initial_state", [](const PaperControllerPy& c) {
        const sim::SimState s = studies::paper_initial_state(*c.model, c.reference(0.0), c.gains.elbow);
        py::dict d;
        d["q0"] = s.q;
        d["qd0"] = s.qdot;
        d["theta_ar0"] = s.theta_ar;
        return d;
      }, "The paper's initial state on the reference at t = 0 (arm on xi_d(0) by inverse kinematics,\n"
         "load at the feedforward equilibrium, robots aligned): a dict q0, qd0, theta_ar0 for\n"
         "System.simulate(duration, controller=c, **c.initial_state()).");

  py::class_<System> system = py::reinterpret_borrow<py::class_<System>>(m.attr("System"));
  system.def(
      "controllability",
      [](const System& s, const py::object& theta_rel, double horizon) {
        control::ControllabilityOptions o;
        o.horizon = horizon;
        const control::ControllabilityReport r = control::analyse_controllability(s.config(), theta_list(theta_rel), o);
        py::dict d;
        d["modes"] = r.modes;
        d["inputs"] = r.inputs;
        d["controllable"] = r.controllable;
        d["rank"] = r.rank;
        d["uncontrollable_dimension"] = r.uncontrollable_dimension;
        d["condition_number"] = r.condition_number;
        d["singular_values"] = r.singular_values;
        d["controllability_matrix"] = r.controllability_matrix;
        d["det_Cs"] = r.det_Cs;
        d["det_Cs_vandermonde"] = r.det_Cs_vandermonde;
        d["design"] = theorem(r.design);
        d["control"] = theorem(r.control);
        d["physical"] = theorem(r.physical);
        d["horizon"] = r.horizon;
        d["gramian"] = r.gramian;
        d["gramian_min_eig"] = r.gramian_min_eig;
        d["gramian_max_eig"] = r.gramian_max_eig;
        d["gramian_energy_min_eig"] = r.gramian_energy_min_eig;
        d["gramian_positive_definite"] = r.gramian_positive_definite;
        d["F"] = r.dynamics.F;
        d["G"] = r.dynamics.G;
        return d;
      },
      py::arg("theta_rel") = py::none(), py::arg("horizon") = 0.0, R"doc(
Theorem 1 for the system's robots: the linearised deflection dynamics (16) x' = F x + G lambda,
x = [delta'; delta] (2m), with thrust angles theta_rel (rad, relative to the load frame; one for
all robots or one per robot; default 0, perpendicular to the load). Returns a dict: controllable,
rank, condition_number, det_Cs (k,), the theorem's design / control / physical conditions
({satisfied, value}), the Gramian over `horizon` s (0: three periods of mode 1), F, G.)doc");
  m.def(
      "vibration_lqr",
      [](const System& s, const py::object& gains) {
        const control::ControlGains g = gains_with(s, gains);
        const control::VibrationLqrProblem p = control::vibration_lqr_problem(*s.model, g);
        const control::LqrResult r = control::vibration_lqr(*s.model, g);
        py::dict d;
        d["success"] = r.ok();
        d["message"] = r.message;
        d["K"] = r.K;
        d["P"] = r.P;
        d["closed_loop_eigenvalues"] = r.closed_loop_eigenvalues;
        d["residual"] = r.residual;
        d["F"] = p.F;
        d["G"] = p.G;
        d["Q"] = p.Q;
        d["R"] = p.R;
        return d;
      },
      py::arg("system"), py::arg("gains") = py::none(),
      "The LQR of (19) on (16) at theta_ar^L = 0: x = [delta'; delta - delta_e] (2m), u = lambda - lambda_ff (k).\n"
      "Returns K (k, 2m) (u = -K x), P (2m, 2m), and the problem F, G, Q, R.");
}

}  // namespace magmas::python

// magmas.System (a validated system and its model, paper Sec. II-III) and magmas.Dynamics (every
// term of eq. (10) at one state, as `magmas dynamics` prints them).
#include <chrono>

#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"
#include "py_common.hpp"

namespace magmas::python {

namespace {

/// Every term of M qdd + C qd + g + K q + D qd = B u at one state (docs/model.md).
struct Dynamics {
  Eigen::VectorXd q, qd, u, theta_ar;
  Eigen::MatrixXd mass_matrix, coriolis_matrix, stiffness, damping, input_matrix;
  Eigen::VectorXd coriolis, gravity;
  std::optional<Eigen::VectorXd> qddot;  ///< with u only
  double kinetic_energy = 0.0, potential_gravity = 0.0, potential_elastic = 0.0, tip_deflection = 0.0;
  Eigen::Vector3d end_effector_pose = Eigen::Vector3d::Zero(), tip_pose = Eigen::Vector3d::Zero();
};

/// The evaluation both System.dynamics and its C++ timing loop run (one code for both, so that
/// the measured binding overhead is only the crossing of the language boundary).
void evaluate(const MagmasModel& model, MagmasData<double>& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
              const Eigen::VectorXd* u, const Eigen::VectorXd* theta_ar, Dynamics& out) {
  forward_kinematics<double>(model, data, q, qd);
  if (theta_ar)
    out.theta_ar = *theta_ar;
  else
    out.theta_ar.setConstant(model.k(), data.theta_bar_l);
  compute_mass_matrix<double>(model, data, q);
  out.mass_matrix = data.mass_matrix;
  compute_coriolis<double>(model, data, q, qd);
  out.coriolis_matrix = data.coriolis_matrix;
  out.coriolis = data.coriolis;
  compute_gravity<double>(model, data, q);
  out.gravity = data.gravity;
  compute_input_matrix<double>(model, data, q, out.theta_ar);
  out.input_matrix = data.input_matrix;
  out.kinetic_energy = kinetic_energy<double>(model, data, q, qd);
  out.potential_gravity = potential_gravity<double>(model, data, q);
  out.potential_elastic = potential_elastic(model, q);
  out.end_effector_pose = end_effector_pose<double>(model, data, q);
  out.tip_pose = load_tip_pose<double>(model, data, q);
  out.tip_deflection = tip_deflection(model, q);
  if (u) {
    forward_dynamics<double>(model, data, q, qd, *u, out.theta_ar);
    out.qddot = data.qddot;
    out.u = *u;
  }
}

/// Arguments as Eigen::Ref: a contiguous float64 array is read in place (no copy on the way in;
/// the binding's overhead is measured by python/benchmarks/bench_bindings.py).
using VectorArg = Eigen::Ref<const Eigen::VectorXd>;

Dynamics dynamics(const System& s, const VectorArg& q, const std::optional<VectorArg>& qd,
                  const std::optional<VectorArg>& u, const std::optional<VectorArg>& theta_ar) {
  const MagmasModel& model = *s.model;
  const int nq = model.nq();
  check_vector(q, nq, "q", "n + m: joint angles, rad, then modal coordinates");
  Dynamics out;
  out.q = q;
  out.qd = qd ? *qd : Eigen::VectorXd::Zero(nq);
  if (qd) check_vector(*qd, nq, "qd", "n + m: joint rates, rad/s, then modal rates");
  if (u) check_vector(*u, model.nu(), "u", "n + k: joint torques, N m, then thrusts, N");
  if (theta_ar) check_vector(*theta_ar, model.k(), "theta_ar", "k: robot attitudes, rad, from the world x axis");
  out.stiffness = model.stiffness_matrix();
  out.damping = model.damping_matrix();
  if (u) out.u = *u;
  if (theta_ar) out.theta_ar = *theta_ar;
  evaluate(model, *s.workspace, out.q, out.qd, u ? &out.u : nullptr, theta_ar ? &out.theta_ar : nullptr, out);
  return out;
}

double cpp_seconds_per_call(const System& s, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                            const Eigen::VectorXd& u, int repetitions) {
  check_vector(q, s.model->nq(), "q", "n + m");
  check_vector(qd, s.model->nq(), "qd", "n + m");
  check_vector(u, s.model->nu(), "u", "n + k");
  if (repetitions < 1) throw InputError("repetitions: expected >= 1, got " + std::to_string(repetitions));
  MagmasData<double> data(*s.model);
  Dynamics out;
  out.stiffness = s.model->stiffness_matrix();
  out.damping = s.model->damping_matrix();
  py::gil_scoped_release release;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < repetitions; ++r) {
    // What System.dynamics does in C++ per call: the copies of the arguments and of K, D too.
    Dynamics d;
    d.q = q;
    d.qd = qd;
    d.stiffness = out.stiffness;
    d.damping = out.damping;
    evaluate(*s.model, data, d.q, d.qd, &u, nullptr, d);
    out.kinetic_energy += d.kinetic_energy * 1e-300;  // keeps the loop from being optimised away
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(t1 - t0).count() / repetitions + out.kinetic_energy * 0.0;
}

Eigen::MatrixXd mode_shapes(const System& s, const Eigen::VectorXd& x, int derivative) {
  const ModalBeam& beam = s.model->beam();
  if (derivative < 0 || derivative > 3)
    throw InputError("derivative: expected 0, 1, 2 or 3, got " + std::to_string(derivative));
  Eigen::MatrixXd out(x.size(), beam.modes());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (!(x(i) >= 0.0 && x(i) <= s.model->load_length()))
      throw InputError("x[" + std::to_string(i) + "]: expected a load point in [0, " +
                       std::to_string(s.model->load_length()) + "] m (from the clamp), got " + std::to_string(x(i)));
    out.row(i) = beam.shape_row(x(i), derivative).transpose();
  }
  return out;
}


}  // namespace

py::dict gains_dict(const control::ControlGains& g) {
  py::dict d;
  d["Ke"] = g.Ke;
  d["De"] = g.De;
  d["attitude_gain"] = g.attitude_gain;
  d["lqr_q_velocity"] = g.lqr_q_velocity;
  d["lqr_q_deflection"] = g.lqr_q_deflection;
  d["lqr_r_thrust"] = g.lqr_r_thrust;
  d["nominal_pose"] = g.nominal_pose;
  d["elbow"] = g.elbow;
  d["null_space_damping"] = g.null_space_damping;
  return d;
}

void bind_system(py::module_& m) {
  py::class_<Dynamics>(m, "Dynamics", R"doc(
Every term of the equation of motion (paper eq. (10)) at one state:
    M(q) qdd + C(q, qd) qd + g(q) + K q + D qd = B(q, theta_ar) u.
Shapes: nq = n + m, nu = n + k. SI units, radians; energies in J.)doc")
      .def_readonly("q", &Dynamics::q, "(nq,) the state's q")
      .def_readonly("qd", &Dynamics::qd, "(nq,) the state's qd")
      .def_readonly("theta_ar", &Dynamics::theta_ar, "(k,) robot attitudes used in B, rad")
      .def_readonly("u", &Dynamics::u, "(nu,) the input given (empty without u)")
      .def_readonly("mass_matrix", &Dynamics::mass_matrix, "(nq, nq) M(q), symmetric positive definite")
      .def_readonly("coriolis_matrix", &Dynamics::coriolis_matrix, "(nq, nq) C(q, qd) (Christoffel symbols)")
      .def_readonly("coriolis", &Dynamics::coriolis, "(nq,) C(q, qd) qd")
      .def_readonly("gravity", &Dynamics::gravity, "(nq,) g(q) = dU_g/dq")
      .def_readonly("stiffness", &Dynamics::stiffness, "(nq, nq) K = blkdiag(0_n, diag(omega^2))")
      .def_readonly("damping", &Dynamics::damping, "(nq, nq) D = blkdiag(0_n, diag(2 zeta omega))")
      .def_readonly("input_matrix", &Dynamics::input_matrix, "(nq, nu) B(q, theta_ar)")
      .def_readonly("qddot", &Dynamics::qddot, "(nq,) forward dynamics qdd, or None without u")
      .def_readonly("kinetic_energy", &Dynamics::kinetic_energy, "T(q, qd), J")
      .def_readonly("potential_gravity", &Dynamics::potential_gravity, "U_g(q), J")
      .def_readonly("potential_elastic", &Dynamics::potential_elastic, "U_el = 1/2 delta^T K delta, J")
      .def_property_readonly("total_energy",
                             [](const Dynamics& d) { return d.kinetic_energy + d.potential_gravity + d.potential_elastic; },
                             "T + U_g + U_el, J")
      .def_readonly("end_effector_pose", &Dynamics::end_effector_pose, "(3,) (x_e, y_e, theta_e): m, m, rad, world")
      .def_property_readonly("tip_position", [](const Dynamics& d) { return Eigen::Vector2d(d.tip_pose.head<2>()); },
                             "(2,) load tip p_f(L), m, world")
      .def_property_readonly("tip_angle", [](const Dynamics& d) { return d.tip_pose(2); },
                             "load-tip angle theta_bar_l + atan w'(L), rad")
      .def_readonly("tip_deflection", &Dynamics::tip_deflection, "w(L) = Phi(L) delta, m (load frame)");

  py::class_<System>(m, "System", R"doc(
A MAGMaS (paper Sec. II): an n-link planar arm, a flexible load with m modes, k aerial robots.
Immutable; built from a system file (README, "Configuration") with the same validation as the CLI:
a bad key raises ValueError naming it, its value and what is expected.
Conventions: SI units, radians. q = [theta (n, rad; theta_1 from the world x axis, the others
relative); delta (m, modal)], u = [tau (n, N m); lambda (k, N)].)doc")
      .def_static(
          "from_yaml",
          [](const std::string& path, const std::optional<std::string>& load) {
            return System::make(io::load_system_file(path, load.value_or("")), path);
          },
          py::arg("path"), py::arg("load") = py::none(),
          "System from a YAML system file; `load`: a load file (`magmas identify --out`) replacing the load's\n"
          "length, EI, rhoA and damping.")
      .def_static(
          "from_dict",
          [](const py::object& d) {
            const std::string source = "<dict>";
            const std::string text = python_to_yaml(d, "System.from_dict");
            try {
              return System::make(io::parse_system_file(text, source), source);
            } catch (const InputError& e) {
              throw InputError("System.from_dict: " + dict_message(e.what(), source));
            }
          },
          py::arg("d"), "System from a dict with the keys of a system file (the same validation).")
      .def_property_readonly("n", [](const System& s) { return s.model->n(); }, "arm joints")
      .def_property_readonly("m", [](const System& s) { return s.model->m(); }, "load modes")
      .def_property_readonly("k", [](const System& s) { return s.model->k(); }, "aerial robots")
      .def_property_readonly("nq", [](const System& s) { return s.model->nq(); }, "n + m")
      .def_property_readonly("nu", [](const System& s) { return s.model->nu(); }, "n + k")
      .def_property_readonly("source", [](const System& s) { return s.source; }, "file it came from, or '<dict>'")
      .def_property_readonly("frequencies_hz", [](const System& s) { return s.model->beam().frequencies_hz(); },
                             "(m,) clamped-load natural frequencies with the robots' masses, Hz")
      .def_property_readonly("omega", [](const System& s) { return s.model->omega(); }, "(m,) the same in rad/s")
      .def_property_readonly("damping_ratio", [](const System& s) { return s.model->damping_ratio(); },
                             "(m,) modal damping ratios")
      .def_property_readonly("gravity", [](const System& s) { return s.model->gravity(); }, "m/s^2, along -y")
      .def_property_readonly("link_lengths", [](const System& s) { return s.model->link_length(); }, "(n,) m")
      .def_property_readonly("link_masses", [](const System& s) { return s.model->link_mass(); }, "(n,) kg")
      .def_property_readonly("torque_limit", [](const System& s) { return s.model->torque_limit(); },
                             "(n,) N m (inf: no limit)")
      .def_property_readonly("load_length", [](const System& s) { return s.model->load_length(); }, "L, m")
      .def_property_readonly("EI", [](const System& s) { return s.model->load_EI(); }, "bending stiffness, N m^2")
      .def_property_readonly("rhoA", [](const System& s) { return s.model->load_rhoA(); }, "linear density, kg/m")
      .def_property_readonly("robot_positions", [](const System& s) { return s.model->robot_position(); },
                             "(k,) m from the clamp")
      .def_property_readonly("robot_masses", [](const System& s) { return s.model->robot_mass(); }, "(k,) kg")
      .def_property_readonly("thrust_min", [](const System& s) { return s.model->thrust_min(); }, "(k,) N")
      .def_property_readonly("thrust_max", [](const System& s) { return s.model->thrust_max(); }, "(k,) N")
      .def_property_readonly("stiffness_matrix", [](const System& s) { return s.model->stiffness_matrix(); },
                             "(nq, nq) K")
      .def_property_readonly("damping_matrix", [](const System& s) { return s.model->damping_matrix(); },
                             "(nq, nq) D")
      .def_property_readonly("gains", [](const System& s) { return gains_dict(s.gains()); },
                             "the file's `control:` block (gains of the paper's controllers), as a dict")
      .def("mode_shapes", &mode_shapes, py::arg("x"), py::arg("derivative") = 0,
           "(len(x), m) Phi(x) (or its `derivative`-th derivative in x, 1/m^d) at load points x (m from the\n"
           "clamp, in [0, L]); mass-normalised with the robots' masses (int phi_i phi_j dmu = delta_ij).")
      .def("yaml", [](const System& s) { return io::system_file_text(*s.file); },
           "The system file's text, every key explicit (System.from_yaml of it gives this system again).")
      .def("dynamics", &dynamics, py::arg("q"), py::arg("qd") = py::none(), py::arg("u") = py::none(),
           py::arg("theta_ar") = py::none(),
           "Every term of eq. (10) at (q, qd) (qd default zero): shapes (nq,), (nq,), u (nu,) optional\n"
           "(then `qddot`), theta_ar (k,) rad optional (default: every robot aligned with the load,\n"
           "thrust perpendicular to it). Returns a Dynamics.")
      .def("_cpp_dynamics_seconds", &cpp_seconds_per_call, py::arg("q"), py::arg("qd"), py::arg("u"),
           py::arg("repetitions") = 10000,
           "Seconds per call of the C++ code System.dynamics runs, timed in a C++ loop (the binding's benchmark).")
      .def("__repr__", [](const System& s) {
        return "<magmas.System n=" + std::to_string(s.model->n()) + " m=" + std::to_string(s.model->m()) +
               " k=" + std::to_string(s.model->k()) + " from " + s.source + ">";
      });
}

}  // namespace magmas::python

// magmas.Command, magmas.Controller (the base of every bound feedback law), magmas.SimulationResult
// and System.simulate (the simulator of lib/include/magmas/sim/simulator.hpp, paper eq. (10)).
//
// Recording: simulate() records, at every controller tick t_j, the state the controller saw and
// the command applied over [t_j, t_j+1) (saturated: the simulator's Observer), and the final
// state at t0 + duration with the last applied command repeated. So the arrays have
// ticks + 1 rows; with control_rate = 1 / dt that is one row per step.
//
// Python controllers: any callable f(t, q, qd, theta_ar) returning (tau, thrust) or
// (tau, thrust, attitude_rate) (numpy arrays or sequences; attitude_rate default zero) or a
// Command. It runs with the GIL held at every tick; a C++ Controller runs with the GIL released.
#include <optional>

#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"
#include "py_common.hpp"

namespace magmas::python {

sim::SimState controller_state(const MagmasModel& model, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                               const std::optional<Eigen::VectorXd>& theta_ar, const std::string& suffix) {
  if (!std::isfinite(t)) throw InputError("t" + suffix + ": expected a finite time (s), got " + std::to_string(t));
  check_vector(q, model.nq(), "q" + suffix, "n + m: joint angles, rad, then modal coordinates");
  check_vector(qd, model.nq(), "qd" + suffix, "n + m: joint rates, rad/s, then modal rates");
  sim::SimState s = sim::SimState::zero(model);
  s.t = t;
  s.q = q;
  s.qdot = qd;
  if (theta_ar) {
    check_vector(*theta_ar, model.k(), "theta_ar" + suffix, "k: robot attitudes, rad, from the world x axis");
    s.theta_ar = *theta_ar;
  } else {
    MagmasData<double> data(model);
    forward_kinematics<double>(model, data, s.q);
    s.theta_ar.setConstant(data.theta_bar_l);
  }
  return s;
}

namespace {

/// A (rows, width) row-major table filled row by row without the GIL: sized for the expected
/// rows up front (grown if a run has more), handed to numpy without a copy (to_numpy).
struct Table {
  Table(int w, std::size_t capacity) : width(static_cast<std::size_t>(w)) { v.resize(capacity * width); }
  void put(std::size_t row, const double* src) {
    if ((row + 1) * width > v.size()) v.resize(std::max(2 * v.size(), (row + 1) * width));
    std::copy_n(src, width, v.data() + row * width);
  }
  void repeat(std::size_t row) {  // row := row - 1 (zeros for row 0)
    if ((row + 1) * width > v.size()) v.resize((row + 1) * width);
    for (std::size_t i = 0; i < width; ++i) v[row * width + i] = row > 0 ? v[(row - 1) * width + i] : 0.0;
  }
  std::size_t width;
  std::vector<double> v;
};

/// The first `rows` rows of a table as a numpy array owning the table's buffer (no copy).
py::array_t<double> to_numpy(Table& t, std::size_t rows, bool one_dimensional = false) {
  const auto r = static_cast<py::ssize_t>(rows), w = static_cast<py::ssize_t>(t.width);
  if (t.width == 0 || rows == 0) return one_dimensional ? py::array_t<double>(r) : py::array_t<double>({r, w});
  auto* buffer = new std::vector<double>(std::move(t.v));
  buffer->resize(rows * t.width);
  py::capsule owner(buffer, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  if (one_dimensional) return py::array_t<double>({r}, buffer->data(), owner);
  return py::array_t<double>({r, w}, buffer->data(), owner);
}

/// What simulate() records at every tick (file comment).
class Recorder final : public sim::Observer {
 public:
  Recorder(const MagmasModel& model, std::size_t capacity)
      : t_(1, capacity), q_(model.nq(), capacity), qd_(model.nq(), capacity), theta_ar_(model.k(), capacity),
        tau_(model.n(), capacity), thrust_(model.k(), capacity), rate_(model.k(), capacity),
        tau_cmd_(model.n(), capacity), thrust_cmd_(model.k(), capacity) {}
  void on_tick(double t, const sim::SimState& s, const sim::Command& commanded, const sim::Command& applied) override {
    put_state(t, s);
    tau_.put(rows_, applied.tau.data());
    thrust_.put(rows_, applied.thrust.data());
    rate_.put(rows_, applied.attitude_rate.data());
    tau_cmd_.put(rows_, commanded.tau.data());
    thrust_cmd_.put(rows_, commanded.thrust.data());
    ++rows_;
  }
  /// The final row: the final state, the last command repeated (zero if there was no tick).
  void finish(const sim::SimState& s) {
    put_state(s.t, s);
    for (Table* table : {&tau_, &thrust_, &rate_, &tau_cmd_, &thrust_cmd_}) table->repeat(rows_);
    ++rows_;
  }
  std::size_t rows() const { return rows_; }

  Table t_, q_, qd_, theta_ar_, tau_, thrust_, rate_, tau_cmd_, thrust_cmd_;

 private:
  void put_state(double t, const sim::SimState& s) {
    t_.put(rows_, &t);
    q_.put(rows_, s.q.data());
    qd_.put(rows_, s.qdot.data());
    theta_ar_.put(rows_, s.theta_ar.data());
  }
  std::size_t rows_ = 0;
};

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct SimulationOutput {
  sim::SimulationResult result;
  std::size_t rows = 0;
  int nq = 0, n = 0, k = 0;
  py::array_t<double> t, q, qd, theta_ar, tau, thrust, attitude_rate, tau_cmd, thrust_cmd, tip_deflection;
};

/// Command from what a Python controller returned (file comment).
void command_from_python(const py::handle& r, const MagmasModel& model, sim::Command& u) {
  auto take = [&](const py::handle& h, Eigen::VectorXd& out, int size, const char* what) {
    const Eigen::VectorXd v = py::cast<Eigen::VectorXd>(h);
    check_vector(v, size, std::string("controller's ") + what, what);
    out = v;
  };
  if (py::isinstance<sim::Command>(r)) {
    const auto& c = r.cast<const sim::Command&>();
    take(py::cast(c.tau), u.tau, model.n(), "tau");
    take(py::cast(c.thrust), u.thrust, model.k(), "thrust");
    take(py::cast(c.attitude_rate), u.attitude_rate, model.k(), "attitude_rate");
    return;
  }
  if (!py::isinstance<py::tuple>(r) && !py::isinstance<py::list>(r))
    throw InputError("controller: expected it to return (tau, thrust) or (tau, thrust, attitude_rate) or a "
                     "magmas.Command, got " + py::repr(r).cast<std::string>());
  const py::sequence s = r.cast<py::sequence>();
  if (s.size() != 2 && s.size() != 3)
    throw InputError("controller: expected (tau, thrust) or (tau, thrust, attitude_rate), got " +
                     std::to_string(s.size()) + " items");
  take(s[0], u.tau, model.n(), "tau");
  take(s[1], u.thrust, model.k(), "thrust");
  if (s.size() == 3)
    take(s[2], u.attitude_rate, model.k(), "attitude_rate");
  else
    u.attitude_rate.setZero();
}

/// A Python callable as a sim::Controller (called with the GIL held).
class PythonController final : public sim::Controller {
 public:
  PythonController(py::function f, const MagmasModel& model) : f_(std::move(f)), model_(model) {}
  void compute(double t, const sim::SimState& s, sim::Command& u) override {
    const py::object r = f_(t, s.q, s.qdot, s.theta_ar);
    command_from_python(r, model_, u);
  }

 private:
  py::function f_;
  const MagmasModel& model_;
};

sim::Command step(Controller& c, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                  const std::optional<Eigen::VectorXd>& theta_ar) {
  const MagmasModel& model = *c.model;
  const sim::SimState s = controller_state(model, t, q, qd, theta_ar);
  sim::Command& u = c.last_command;
  if (u.tau.size() != model.n() || u.thrust.size() != model.k()) u = sim::Command::zero(model);
  if (c.calls_python) {
    c.impl->compute(t, s, u);
  } else {
    py::gil_scoped_release release;
    c.impl->compute(t, s, u);
  }
  return u;
}

SimulationOutput simulate(const System& sys, double duration, double dt, const std::optional<Eigen::VectorXd>& q0,
                          const std::optional<Eigen::VectorXd>& qd0, const std::optional<Eigen::VectorXd>& theta_ar0,
                          const py::object& controller, std::optional<double> control_rate,
                          const std::string& integrator, double rtol, const std::optional<Eigen::VectorXd>& tau,
                          const std::optional<Eigen::VectorXd>& thrust, const std::vector<py::dict>& pulses,
                          const std::string& log, double energy_tolerance, bool record, double t0) {
  const MagmasModel& model = *sys.model;
  const int n = model.n(), nq = model.nq(), k = model.k();
  const sim::SimState s0 = controller_state(model, t0, q0 ? *q0 : Eigen::VectorXd::Zero(nq),
                                            qd0 ? *qd0 : Eigen::VectorXd::Zero(nq), theta_ar0, "0");
  sim::SimulationOptions so;
  so.duration = duration;
  so.dt = dt;
  so.energy_tolerance = energy_tolerance;
  if (integrator == "rk4") {
    so.integrator = sim::IntegratorKind::kRk4;
  } else if (integrator == "adaptive") {
    so.integrator = sim::IntegratorKind::kAdaptive;
    so.adaptive.rtol = rtol;
    so.adaptive.atol = rtol * 1e-2;
  } else {
    throw InputError("integrator: expected 'rk4' or 'adaptive', got '" + integrator + "'");
  }
  so.control_rate = control_rate ? *control_rate : (integrator == "rk4" && dt > 0.0 ? 1.0 / dt : 1000.0);
  so.log_path = log;
  for (std::size_t i = 0; i < pulses.size(); ++i) {
    const py::dict& d = pulses[i];
    const std::string where = "pulses[" + std::to_string(i) + "]";
    sim::ForcePulse p;
    for (const auto& [key, value] : d) {
      const std::string name = py::str(key);
      try {
        if (name == "position") p.position = value.cast<double>();
        else if (name == "force") p.force = value.cast<Eigen::Vector2d>();
        else if (name == "start") p.start = value.cast<double>();
        else if (name == "duration") p.duration = value.cast<double>();
        else throw InputError(where + ": unknown key '" + name + "' (expected position, force, start, duration)");
      } catch (const py::cast_error&) {
        throw InputError(where + "." + name + ": expected " + (name == "force" ? "2 numbers (N, world x and y)" : "a number") +
                         ", got " + py::repr(value).cast<std::string>());
      }
    }
    so.pulses.push_back(p);
  }
  if (const ValidationError e = so.validate(model)) throw InputError("simulate: " + *e);

  std::shared_ptr<Controller> bound;
  std::unique_ptr<sim::Controller> local;
  bool needs_gil = false;
  if (controller.is_none()) {
    sim::Command u = sim::Command::zero(model);
    if (tau) check_vector(*tau, n, "tau", "n: constant joint torques, N m"), u.tau = *tau;
    if (thrust) check_vector(*thrust, k, "thrust", "k: constant thrusts, N"), u.thrust = *thrust;
    local = std::make_unique<sim::ConstantInput>(u);
  } else {
    if (tau || thrust) throw InputError("simulate: tau and thrust are the constant input of a run without controller");
    if (py::isinstance<Controller>(controller)) {
      bound = controller.cast<std::shared_ptr<Controller>>();
      if (bound->model != sys.model && (bound->model->nq() != nq || bound->model->nu() != model.nu()))
        throw InputError("controller: made for a system with nq = " + std::to_string(bound->model->nq()) +
                         ", nu = " + std::to_string(bound->model->nu()) + ", this one has nq = " +
                         std::to_string(nq) + ", nu = " + std::to_string(model.nu()));
      needs_gil = bound->calls_python;
    } else if (py::isinstance<py::function>(controller)) {
      local = std::make_unique<PythonController>(controller.cast<py::function>(), model);
      needs_gil = true;
    } else {
      throw InputError("controller: expected None, a magmas.Controller or a callable f(t, q, qd, theta_ar), got " +
                       py::repr(controller).cast<std::string>());
    }
  }
  sim::Controller& c = bound ? *bound->impl : *local;

  const std::size_t capacity = static_cast<std::size_t>(std::ceil(duration * so.control_rate)) + 2;
  std::unique_ptr<Recorder> recorder = record ? std::make_unique<Recorder>(model, capacity) : nullptr;
  SimulationOutput out;
  sim::Simulator simulator(model, so);
  if (needs_gil) {
    out.result = simulator.run(s0, c, recorder.get());
  } else {
    py::gil_scoped_release release;
    out.result = simulator.run(s0, c, recorder.get());
  }
  out.n = n, out.nq = nq, out.k = k;
  if (recorder) {
    recorder->finish(out.result.final_state);
    const std::size_t rows = out.rows = recorder->rows();
    out.tip_deflection = py::array_t<double>(static_cast<py::ssize_t>(rows));
    const Eigen::Map<const RowMajor> Q(recorder->q_.v.data(), static_cast<Eigen::Index>(rows), nq);
    double* w = out.tip_deflection.mutable_data();
    for (std::size_t r = 0; r < rows; ++r) w[r] = tip_deflection(model, Q.row(static_cast<Eigen::Index>(r)).transpose());
    out.t = to_numpy(recorder->t_, rows, true);
    out.q = to_numpy(recorder->q_, rows);
    out.qd = to_numpy(recorder->qd_, rows);
    out.theta_ar = to_numpy(recorder->theta_ar_, rows);
    out.tau = to_numpy(recorder->tau_, rows);
    out.thrust = to_numpy(recorder->thrust_, rows);
    out.attitude_rate = to_numpy(recorder->rate_, rows);
    out.tau_cmd = to_numpy(recorder->tau_cmd_, rows);
    out.thrust_cmd = to_numpy(recorder->thrust_cmd_, rows);
  }
  return out;
}

py::dict energies(const sim::Energies& e) {
  py::dict d;
  d["kinetic"] = e.kinetic;
  d["gravity"] = e.gravity;
  d["elastic"] = e.elastic;
  d["total"] = e.total();
  return d;
}

}  // namespace

void bind_simulation(py::module_& m) {
  py::class_<sim::Command>(m, "Command", "A controller's command: tau (n,) N m, thrust (k,) N, attitude_rate (k,) rad/s.")
      .def(py::init([](const Eigen::VectorXd& tau, const Eigen::VectorXd& thrust,
                       const std::optional<Eigen::VectorXd>& rate) {
             sim::Command c{tau, thrust, rate ? *rate : Eigen::VectorXd::Zero(thrust.size())};
             return c;
           }),
           py::arg("tau"), py::arg("thrust"), py::arg("attitude_rate") = py::none())
      .def_readwrite("tau", &sim::Command::tau, "(n,) joint torques, N m")
      .def_readwrite("thrust", &sim::Command::thrust, "(k,) thrust magnitudes, N, along each robot's body y axis")
      .def_readwrite("attitude_rate", &sim::Command::attitude_rate, "(k,) robot attitude rates, rad/s")
      .def_property_readonly("u", [](const sim::Command& c) {
        Eigen::VectorXd u(c.tau.size() + c.thrust.size());
        u << c.tau, c.thrust;
        return u;
      }, "(n + k,) [tau; thrust]")
      .def("__repr__", [](const sim::Command& c) {
        return "<magmas.Command tau=" + py::repr(py::cast(c.tau)).cast<std::string>() +
               " thrust=" + py::repr(py::cast(c.thrust)).cast<std::string>() + ">";
      });

  py::class_<Controller, std::shared_ptr<Controller>>(m, "Controller", R"doc(
A feedback law implemented in C++ (the paper's controllers, the MPCs). Stateful: step() and
System.simulate advance it (a warm start, a reference's clock). simulate() runs it without the
interpreter in the loop.)doc")
      .def("step", &step, py::arg("t"), py::arg("q"), py::arg("qd"), py::arg("theta_ar") = py::none(),
           "The command at time t (s) for the state q, qd (nq,) and robot attitudes theta_ar (k,) rad\n"
           "(default: aligned with the load). Returns a Command (not saturated).")
      .def_property_readonly("name", [](const Controller& c) { return c.name; }, "the law: proposed, feedforward, pd, LinearMpc, ...")
      .def("__repr__", [](const Controller& c) { return "<magmas.Controller " + c.name + ">"; });

  py::class_<SimulationOutput>(m, "SimulationResult", R"doc(
A simulation (System.simulate). Arrays have one row per controller tick plus the final time
(ticks + 1 rows): the state the controller saw and the command applied from then on (saturated
to the torque and thrust limits; *_cmd: as commanded). `status` is 'success' only when the run
ended and its energy balance holds; 'inaccurate' means the trajectory may be wrong (see message).)doc")
      .def_property_readonly("status", [](const SimulationOutput& o) { return std::string(sim::to_string(o.result.status)); },
                             "'success', 'inaccurate' (energy balance off: may be wrong), 'non-finite', 'blow-up', 'integrator-failure'")
      .def_property_readonly("success", [](const SimulationOutput& o) { return o.result.ok(); }, "status == 'success'")
      .def_property_readonly("message", [](const SimulationOutput& o) { return o.result.message; },
                             "'' on success; else the time, the coordinate and what to try")
      .def_property_readonly("note", [](const SimulationOutput& o) { return o.result.note; },
                             "what the simulator chose (RK4 substeps on a stiff load), or ''")
      .def_readonly("t", &SimulationOutput::t, "(N,) s")
      .def_readonly("q", &SimulationOutput::q, "(N, nq)")
      .def_readonly("qd", &SimulationOutput::qd, "(N, nq)")
      .def_readonly("theta_ar", &SimulationOutput::theta_ar, "(N, k) robot attitudes, rad")
      .def_readonly("tau", &SimulationOutput::tau, "(N, n) applied joint torques, N m")
      .def_readonly("thrust", &SimulationOutput::thrust, "(N, k) applied thrusts, N")
      .def_readonly("attitude_rate", &SimulationOutput::attitude_rate, "(N, k) rad/s")
      .def_readonly("tau_cmd", &SimulationOutput::tau_cmd, "(N, n) commanded torques, N m")
      .def_readonly("thrust_cmd", &SimulationOutput::thrust_cmd, "(N, k) commanded thrusts, N")
      .def_readonly("tip_deflection", &SimulationOutput::tip_deflection, "(N,) w(L), m")
      .def_property_readonly("u", [](const SimulationOutput& o) {
        py::module_ np = py::module_::import("numpy");
        return np.attr("hstack")(py::make_tuple(o.tau, o.thrust));
      }, "(N, n + k) applied [tau, thrust]")
      .def_property_readonly("final_q", [](const SimulationOutput& o) { return o.result.final_state.q; },
                             "(nq,) at the end (on failure: the last good break point)")
      .def_property_readonly("final_qd", [](const SimulationOutput& o) { return o.result.final_state.qdot; }, "(nq,)")
      .def_property_readonly("final_time", [](const SimulationOutput& o) { return o.result.final_state.t; }, "s")
      .def_property_readonly("energy_residual", [](const SimulationOutput& o) { return o.result.energy_residual; },
                             "E(end) - E(0) - (W_in - W_d), J (0 for the exact solution)")
      .def_property_readonly("energy_scale", [](const SimulationOutput& o) { return o.result.energy_scale; }, "J")
      .def_property_readonly("relative_energy_residual",
                             [](const SimulationOutput& o) { return o.result.relative_energy_residual(); },
                             "|energy_residual| / energy_scale (> energy_tolerance: status 'inaccurate')")
      .def_property_readonly("initial_energy", [](const SimulationOutput& o) { return energies(o.result.initial_energy); },
                             "dict kinetic, gravity, elastic, total, J")
      .def_property_readonly("final_energy", [](const SimulationOutput& o) { return energies(o.result.final_energy); }, "as initial_energy")
      .def_property_readonly("work_in", [](const SimulationOutput& o) { return o.result.work_in; }, "J")
      .def_property_readonly("work_damping", [](const SimulationOutput& o) { return o.result.work_damping; }, "J")
      .def_property_readonly("omega_max", [](const SimulationOutput& o) { return o.result.omega_max; }, "rad/s")
      .def_property_readonly("step", [](const SimulationOutput& o) { return o.result.step; }, "RK4 step used, s")
      .def_property_readonly("substeps", [](const SimulationOutput& o) { return o.result.substeps; }, "RK4 steps per dt (> 1: a stiff load)")
      .def_property_readonly("steps", [](const SimulationOutput& o) { return o.result.steps; }, "accepted integrator steps")
      .def_property_readonly("evaluations", [](const SimulationOutput& o) { return o.result.evaluations; }, "dynamics evaluations")
      .def_property_readonly("controller_ticks", [](const SimulationOutput& o) { return o.result.controller_ticks; }, "ticks (rows - 1)")
      .def_property_readonly("saturation", [](const SimulationOutput& o) {
        py::dict d;
        d["torque_ticks"] = o.result.saturation.torque_ticks;
        d["torque_time"] = o.result.saturation.torque_time;
        d["thrust_ticks"] = o.result.saturation.thrust_ticks;
        d["thrust_time"] = o.result.saturation.thrust_time;
        return d;
      }, "per actuator: ticks clamped and time held clamped, s")
      .def_property_readonly("wall_time", [](const SimulationOutput& o) { return o.result.wall_time; },
                             "s, of the C++ simulator run")
      .def("__repr__", [](const SimulationOutput& o) {
        return "<magmas.SimulationResult " + std::string(sim::to_string(o.result.status)) + ", " +
               std::to_string(o.rows) + " rows, t_final " + std::to_string(o.result.final_state.t) + " s>";
      });

  py::class_<System> system = py::reinterpret_borrow<py::class_<System>>(m.attr("System"));
  system.def("simulate", &simulate, py::arg("duration"), py::arg("dt") = 1e-3, py::arg("q0") = py::none(),
             py::arg("qd0") = py::none(), py::arg("theta_ar0") = py::none(), py::arg("controller") = py::none(),
             py::arg("control_rate") = py::none(), py::arg("integrator") = "rk4", py::arg("rtol") = 1e-9,
             py::arg("tau") = py::none(), py::arg("thrust") = py::none(),
             py::arg("pulses") = std::vector<py::dict>{}, py::arg("log") = "", py::arg("energy_tolerance") = 1e-4,
             py::arg("record") = true, py::arg("t0") = 0.0, R"doc(
Simulates eq. (10) over [t0, t0 + duration] s (RK4 with step dt s, substepped on a stiff load; or
integrator='adaptive' with relative tolerance rtol).
q0, qd0 (nq,): initial state (default zero); theta_ar0 (k,): robot attitudes, rad (default:
aligned with the load). controller: None (constant input tau (n,) N m, thrust (k,) N; default
zero: the free response), a magmas.Controller, or a callable f(t, q, qd, theta_ar) -> (tau,
thrust[, attitude_rate]) (runs the interpreter at every tick). control_rate: controller ticks
per second, Hz (default 1 / dt for RK4, else 1000). pulses: list of dicts {position (m from the
clamp), force (2,) N world, start s, duration s}. log: CSV path (the CLI's columns) or ''.
record=False returns no arrays (final state and report only). Returns a SimulationResult.)doc");
}

}  // namespace magmas::python

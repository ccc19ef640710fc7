// Bindings of the optimal control (see py_common.hpp, bind_ocp):
//  - magmas.plan / magmas.PlanResult: the planner of ocp/magmas_plan.hpp (what `magmas plan` runs);
//  - magmas.LinearMpc: the paper's proposed controller (12) with its vibration law (19) replaced by
//    the sampled linear MPC of qp/sampled_vibration_law.hpp (what `magmas bench lqr-vs-mpc` calls mpc,
//    dlqr and lqr);
//  - magmas.NonlinearMpc, magmas.RtiMpc: the nonlinear MPCs of ocp/nonlinear_mpc.hpp, ocp/rti_mpc.hpp,
//    which replace the whole controller (arm and thrust).
// Every controller is a magmas.Controller (py_common.hpp): `impl` owns (through an aliasing
// shared_ptr) the C++ controller, its reference and the model, so System.simulate may run it after
// the Python object is gone.
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "magmas/ocp/nonlinear_mpc.hpp"
#include "magmas/ocp/rti_mpc.hpp"
#include "magmas/qp/sampled_vibration_law.hpp"
#include "py_common.hpp"
#include "studies/paper_study.hpp"

namespace magmas::python {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// plan

/// A solved (or failed) plan, with what it was solved for. Arrays are (points, size), P points
/// (N + 1 trapezoidal, 2N + 1 Hermite-Simpson, N intervals).
struct PlanResult {
  std::shared_ptr<const MagmasModel> model;
  ocp::PlanTask task;        ///< the task as solved (after the overrides of plan())
  ocp::PlanReport report;
  std::string task_source;   ///< the YAML path, or "<dict>"
};

ocp::PlanTask read_task(const System& s, const py::handle& task) {
  if (py::isinstance<py::dict>(task)) {
    const std::string source = "<dict>";
    const std::string text = python_to_yaml(task, "plan: task");
    try {
      return io::parse_task(text, s.config(), source);
    } catch (const InputError& e) {
      throw InputError("plan: task: " + dict_message(e.what(), source));
    }
  }
  if (py::isinstance<py::str>(task) || py::hasattr(task, "__fspath__"))
    return io::load_task(py::str(task).cast<std::string>(), s.config());
  throw InputError("plan: task: expected a dict (the keys of a task file) or the path of a task file, found " +
                   py::repr(task).cast<std::string>());
}

ocp::Transcription parse_transcription(const std::string& name, const std::string& who) {
  if (name == "hermite-simpson") return ocp::Transcription::kHermiteSimpson;
  if (name == "trapezoidal") return ocp::Transcription::kTrapezoidal;
  throw InputError(who + ": expected hermite-simpson or trapezoidal, found '" + name + "'");
}

PlanResult plan(const System& s, const py::object& task_arg, std::optional<int> intervals,
                std::optional<std::string> transcription, std::optional<std::string> hessian,
                std::optional<int> max_iterations, std::optional<double> tolerance, double replay_control_rate,
                const PlanResult* warm_start) {
  PlanResult r;
  r.model = s.model;
  r.task = read_task(s, task_arg);
  r.task_source = r.task.source;
  // The overrides, as `magmas plan --intervals/--transcription/--hessian` (verb_plan.cpp).
  if (intervals) {
    r.task.grid.intervals = *intervals;
    if (auto e = r.task.grid.validate()) throw InputError("plan: intervals: " + *e);
  }
  if (transcription) r.task.grid.transcription = parse_transcription(*transcription, "plan: transcription");
  if (hessian) {
    if (*hessian == "exact") r.task.solver.exact_hessian = true;
    else if (*hessian == "limited-memory") r.task.solver.exact_hessian = false;
    else throw InputError("plan: hessian: expected exact or limited-memory, found '" + *hessian + "'");
  }
  if (max_iterations) r.task.solver.max_iterations = *max_iterations;
  if (tolerance) r.task.solver.tolerance = *tolerance;
  if (auto e = r.task.solver.validate()) throw InputError("plan: " + *e);
  if (!(replay_control_rate > 0.0 && std::isfinite(replay_control_rate)))
    throw InputError("plan: replay_control_rate: expected a finite rate > 0 Hz, got " +
                     std::to_string(replay_control_rate));
  const ocp::CollocationResult* warm = nullptr;
  if (warm_start) {
    const ocp::CollocationResult& w = warm_start->report.solution;
    const ocp::TranscribedTask probe = ocp::transcribe(*s.model, r.task);
    if (w.states.rows() != probe.guess.states.rows() || w.states.cols() != probe.guess.states.cols() ||
        w.controls.rows() != probe.guess.controls.rows())
      throw InputError("plan: warm_start: a plan of " + std::to_string(w.states.cols()) + " points and " +
                       std::to_string(w.states.rows()) + " states, expected " +
                       std::to_string(probe.guess.states.cols()) + " points and " +
                       std::to_string(probe.guess.states.rows()) + " states (the same system, transcription and intervals)");
    warm = &w;
  }
  {
    py::gil_scoped_release release;
    r.report = ocp::plan(*s.model, r.task, warm, replay_control_rate);
  }
  return r;
}

/// Row `row` of the plan's outputs as a (P,) array.
Eigen::VectorXd output_row(const PlanResult& r, int row) { return r.report.solution.outputs.row(row).transpose(); }

/// (P, k) thrust magnitudes |f_j| (N) or attitudes atan2(-fx, fy) (rad).
Eigen::MatrixXd thrust_columns(const PlanResult& r, bool attitude) {
  const ocp::CollocationResult& s = r.report.solution;
  const int n = r.model->n(), k = r.model->k();
  Eigen::MatrixXd out(s.controls.cols(), k);
  for (Eigen::Index p = 0; p < s.controls.cols(); ++p)
    for (int j = 0; j < k; ++j) {
      const double fx = s.controls(n + 2 * j, p), fy = s.controls(n + 2 * j + 1, p);
      out(p, j) = attitude ? std::atan2(-fx, fy) : std::hypot(fx, fy);
    }
  return out;
}

py::list warnings_list(const PlanResult& r) {
  py::list l;
  for (const ocp::PlanWarning& w : r.report.warnings) {
    py::dict d;
    d["code"] = w.code;
    d["message"] = w.message;
    l.append(d);
  }
  return l;
}

py::list violations_list(const PlanResult& r) {
  py::list l;
  for (const ocp::ConstraintViolation& v : r.report.solution.largest_violations) {
    py::dict d;
    d["kind"] = v.kind;
    d["name"] = v.name;
    d["time_begin"] = v.time_begin;
    d["time_end"] = v.time_end;
    d["value"] = v.value;
    d["lower"] = v.lower;
    d["upper"] = v.upper;
    d["amount"] = v.amount;
    d["scaled"] = v.scaled;
    d["text"] = v.describe();
    l.append(d);
  }
  return l;
}

// ---------------------------------------------------------------------------------------------
// References of the MPCs: the end-effector pose xi_d(t) = (x_e, y_e, theta_e) (m, m, rad, world),
// its rate and acceleration (control::PoseReference).

/// The end-effector reference along a plan: xi, xi' = J_xi theta', xi'' = J_xi theta'' + Jdot theta'
/// at the plan's points (theta'' from the plan's dynamics outputs), a cubic Hermite of (xi, xi')
/// between points for pose and rate, the acceleration linear between points. Held at the first
/// point before t = 0 and at the last (at rest) after T.
class PlanPoseReference {
 public:
  explicit PlanPoseReference(const PlanResult& r) {
    const MagmasModel& model = *r.model;
    const ocp::CollocationResult& s = r.report.solution;
    const int n = model.n(), nq = model.nq();
    if (s.time.size() < 2 || s.outputs.rows() < 2 * nq)
      throw InputError("reference: the plan has no trajectory (status '" + r.report.outcome + "')");
    if (!s.success) throw InputError("reference: the plan failed (" + s.status + "); track a solved plan");
    const Eigen::Index P = s.time.size();
    t_ = s.time;
    xi_.resize(3, P);
    xid_.resize(3, P);
    xidd_.resize(3, P);
    MagmasData<double> data(model);
    Eigen::MatrixXd J(3, n);
    for (Eigen::Index p = 0; p < P; ++p) {
      const Eigen::VectorXd q = s.states.col(p).head(nq), qd = s.states.col(p).segment(nq, nq);
      const Eigen::VectorXd qdd = s.outputs.col(p).segment(nq, nq);
      xi_.col(p) = end_effector_pose<double>(model, data, q);
      end_effector_jacobian(model, data, q, J);
      xid_.col(p) = J * qd.head(n);
      xidd_.col(p) = J * qdd.head(n) + end_effector_jacobian_dot_times_qdot<double>(model, data, q, qd);
    }
  }
  control::PoseReference operator()(double t) const {
    control::PoseReference r;
    const Eigen::Index P = t_.size();
    if (!(t > t_(0))) {
      r.pose = xi_.col(0);
      return r;
    }
    if (t >= t_(P - 1)) {
      r.pose = xi_.col(P - 1);
      return r;
    }
    Eigen::Index p = 0;
    while (p + 2 < P && t_(p + 1) <= t) ++p;
    const double h = t_(p + 1) - t_(p), s = (t - t_(p)) / h;
    const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
    const double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
    const double d00 = (6 * s * s - 6 * s) / h, d10 = 3 * s * s - 4 * s + 1;
    const double d01 = (-6 * s * s + 6 * s) / h, d11 = 3 * s * s - 2 * s;
    r.pose = h00 * xi_.col(p) + h10 * h * xid_.col(p) + h01 * xi_.col(p + 1) + h11 * h * xid_.col(p + 1);
    r.velocity = d00 * xi_.col(p) + d10 * xid_.col(p) + d01 * xi_.col(p + 1) + d11 * xid_.col(p + 1);
    r.acceleration = (1 - s) * xidd_.col(p) + s * xidd_.col(p + 1);
    return r;
  }

 private:
  Eigen::VectorXd t_;
  Eigen::MatrixXd xi_, xid_, xidd_;
};

/// A Python object whose last reference is dropped under the GIL (whatever thread frees it).
std::shared_ptr<py::object> hold_python(py::object o) {
  return std::shared_ptr<py::object>(new py::object(std::move(o)), [](py::object* p) {
    py::gil_scoped_acquire gil;
    delete p;
  });
}

Eigen::Vector3d vector3(const py::handle& h, const std::string& name) {
  Eigen::VectorXd v;
  try {
    v = h.cast<Eigen::VectorXd>();
  } catch (const py::cast_error&) {
    throw InputError(name + ": expected 3 numbers (x, y (m), angle (rad)), found " + py::repr(h).cast<std::string>());
  }
  check_vector(v, 3, name, "x, y (m), angle (rad)");
  return v;
}

using PoseFn = std::function<control::PoseReference(double)>;

/// What an MPC tracks (see the constructors' docstrings).
struct ReferenceChoice {
  PoseFn fn;
  bool calls_python = false;
  std::string kind;  ///< "eight", "hold", "plan", "callable"
};

/// A Python reference's return: a pose (3,), or (pose, velocity, acceleration), each (3,).
control::PoseReference pose_from_python(const py::handle& v, double t) {
  control::PoseReference r;
  const std::string who = "reference(" + std::to_string(t) + ")";
  // (pose, velocity, acceleration) when the first entry is itself a sequence (an array, a list).
  if ((py::isinstance<py::tuple>(v) || py::isinstance<py::list>(v)) && py::len(v) == 3 &&
      py::hasattr(v[py::int_(0)], "__len__")) {
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(v);
    r.pose = vector3(seq[0], who + " pose");
    r.velocity = vector3(seq[1], who + " velocity");
    r.acceleration = vector3(seq[2], who + " acceleration");
  } else {
    r.pose = vector3(v, who);
  }
  return r;
}

ReferenceChoice make_reference(const System& s, const py::object& ref) {
  ReferenceChoice c;
  if (ref.is_none() || (py::isinstance<py::str>(ref) && ref.cast<std::string>() == "eight")) {
    c.fn = control::EightShapedTrajectory(s.gains().nominal_pose);
    c.kind = "eight";
  } else if (py::isinstance<py::str>(ref) && ref.cast<std::string>() == "hold") {
    const Eigen::Vector3d pose = s.gains().nominal_pose;
    c.fn = [pose](double) {
      control::PoseReference r;
      r.pose = pose;
      return r;
    };
    c.kind = "hold";
  } else if (py::isinstance<py::str>(ref)) {
    throw InputError("reference: expected 'eight', 'hold', a pose (3,), a PlanResult or a callable, found '" +
                     ref.cast<std::string>() + "'");
  } else if (py::isinstance<PlanResult>(ref)) {
    const PlanResult& plan = ref.cast<const PlanResult&>();
    if (plan.model != s.model && (plan.model->n() != s.model->n() || plan.model->nq() != s.model->nq()))
      throw InputError("reference: the plan is of another system (n " + std::to_string(plan.model->n()) + ", nq " +
                       std::to_string(plan.model->nq()) + "; expected n " + std::to_string(s.model->n()) + ", nq " +
                       std::to_string(s.model->nq()) + ")");
    c.fn = PlanPoseReference(plan);
    c.kind = "plan";
  } else if (PyCallable_Check(ref.ptr())) {
    std::shared_ptr<py::object> f = hold_python(ref);
    c.fn = [f](double t) {
      py::gil_scoped_acquire gil;
      return pose_from_python((*f)(t), t);
    };
    c.calls_python = true;
    c.kind = "callable";
  } else {
    const Eigen::Vector3d pose = vector3(ref, "reference");
    c.fn = [pose](double) {
      control::PoseReference r;
      r.pose = pose;
      return r;
    };
    c.kind = "hold";
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
// The controllers

/// What each MPC class shares: the reference, the last command and the step() of the brief.
struct MpcController : Controller {
  ReferenceChoice reference;
  int elbow = 1;
  sim::Command command;  ///< the last command of step() (compute() receives it, as in simulate)

  void init_common(const System& s, ReferenceChoice ref, int elbow_branch, std::string kind) {
    model = s.model;
    reference = std::move(ref);
    calls_python = reference.calls_python;
    elbow = elbow_branch;
    command = sim::Command::zero(*s.model);
    name = std::move(kind);
  }
  /// The diagnostics of the last compute() into `out` (ticks_before: the tick count before it).
  virtual void diagnostics(py::dict& out, std::size_t ticks_before) const = 0;
  virtual std::size_t tick_count() const = 0;

  /// One call of the C++ compute() at time t (s) and the state (q, qd (nq,), theta_ar (k,) rad,
  /// default: every robot aligned with the load).
  sim::Command step(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                    const std::optional<Eigen::VectorXd>& theta_ar) {
    const sim::SimState state = controller_state(*model, t, q, qd, theta_ar);
    const std::size_t before = tick_count();
    const auto w0 = std::chrono::steady_clock::now();
    {
      // A Python reference takes the GIL back itself.
      py::gil_scoped_release release;
      impl->compute(t, state, command);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    py::dict out;
    out["wall_seconds"] = wall;
    diagnostics(out, before);
    last_step = out;
    return command;
  }
  py::dict last_step;  ///< the diagnostics of the last step() (empty before the first)

  /// The state on the reference at t = 0 (studies::paper_initial_state: the arm on xi_d(0) by the
  /// inverse kinematics of the `elbow` branch, rates J^-1 xi_d'(0), the load at the feedforward
  /// equilibrium (15), robots aligned with the load).
  py::dict initial_state() const {
    const sim::SimState s0 = studies::paper_initial_state(*model, reference.fn(0.0), elbow);
    py::dict d;
    d["q0"] = s0.q;
    d["qd0"] = s0.qdot;
    d["theta_ar0"] = s0.theta_ar;
    return d;
  }
};

/// The parts of an MPC's impl: the aliasing shared_ptr `impl` points at `controller` and owns
/// all of them (the model the C++ controller refers to, its reference).
template <class C>
struct Parts {
  std::shared_ptr<const MagmasModel> model;
  PoseFn reference;
  std::unique_ptr<C> controller;
};

py::dict weights_from(const ocp::NmpcWeights& w) {
  py::dict d;
  d["joint_angle"] = w.joint_angle;
  d["joint_rate"] = w.joint_rate;
  d["torque"] = w.torque;
  d["vibration_scale"] = w.vibration_scale;
  d["terminal_factor"] = w.terminal_factor;
  return d;
}

/// NmpcWeights from a dict of some of its fields (the C++ defaults for the others).
ocp::NmpcWeights weights_to(const std::optional<py::dict>& d, const std::string& who) {
  ocp::NmpcWeights w;
  if (!d) return w;
  for (const auto& [key, value] : *d) {
    const std::string k = py::str(key).cast<std::string>();
    double* field = k == "joint_angle"       ? &w.joint_angle
                    : k == "joint_rate"      ? &w.joint_rate
                    : k == "torque"          ? &w.torque
                    : k == "vibration_scale" ? &w.vibration_scale
                    : k == "terminal_factor" ? &w.terminal_factor
                                             : nullptr;
    if (!field)
      throw InputError(who + ": weights." + k +
                       ": unknown weight (expected joint_angle, joint_rate, torque, vibration_scale, terminal_factor)");
    try {
      *field = value.cast<double>();
    } catch (const py::cast_error&) {
      throw InputError(who + ": weights." + k + ": expected a number, found " + py::repr(value).cast<std::string>());
    }
  }
  if (auto e = w.validate(who)) throw InputError(*e);
  return w;
}

py::dict reference_dict(const ocp::MpcTrackingProblem& tr, const MagmasModel& model, double t) {
  Eigen::VectorXd x(2 * model.nq()), u(model.n() + 2 * model.k());
  tr.reference_at(t, x, u);
  Eigen::VectorXd thrust(model.k());
  for (int j = 0; j < model.k(); ++j) thrust(j) = std::hypot(u(model.n() + 2 * j), u(model.n() + 2 * j + 1));
  py::dict d;
  d["q"] = Eigen::VectorXd(x.head(model.nq()));
  d["qd"] = Eigen::VectorXd(x.tail(model.nq()));
  d["tau"] = Eigen::VectorXd(u.head(model.n()));
  d["thrust_force"] = Eigen::MatrixXd(u.tail(2 * model.k()).reshaped(2, model.k()).transpose());
  d["thrust"] = thrust;
  return d;
}

py::dict tick_dict(const ocp::NmpcTick& k) {
  py::dict d;
  d["time"] = k.time;
  d["solve_seconds"] = k.solve_seconds;
  d["ipopt_seconds"] = k.ipopt_seconds;
  d["iterations"] = k.iterations;
  d["success"] = k.success;
  d["thrust_bound_violation"] = k.thrust_bound_violation;
  d["status"] = k.status;
  return d;
}

py::dict tick_dict(const ocp::RtiTick& k) {
  py::dict d;
  d["time"] = k.time;
  d["preparation_seconds"] = k.preparation_seconds;
  d["feedback_seconds"] = k.feedback_seconds;
  d["qp_iterations"] = k.qp_iterations;
  d["success"] = k.success;
  d["max_slack"] = k.max_slack;
  d["status"] = k.status;
  return d;
}

/// magmas.NonlinearMpc and magmas.RtiMpc: a nonlinear MPC of ocp/ (Mpc = ocp::NonlinearMpc or
/// ocp::RtiMpc) that solves at ticks, with the tracking problem of mpc_tracking_problem.hpp.
template <class Mpc>
struct TickedMpcController final : MpcController {
  std::shared_ptr<Parts<Mpc>> parts;
  const Mpc& mpc() const { return *parts->controller; }
  std::size_t tick_count() const override { return mpc().ticks().size(); }
  void diagnostics(py::dict& out, std::size_t before) const override {
    const auto& ticks = mpc().ticks();
    out["tick"] = ticks.size() > before ? py::object(tick_dict(ticks.back())) : py::object(py::none());
    out["failures"] = mpc().failures();
  }
  /// The controller of `settings` (its elbow already resolved) tracking `reference` on `s`.
  template <class Settings>
  static std::shared_ptr<TickedMpcController> make(const System& s, const py::object& reference,
                                                   const Settings& settings, const std::string& name) {
    auto self = std::make_shared<TickedMpcController>();
    self->init_common(s, make_reference(s, reference), settings.elbow, name);
    auto parts = std::make_shared<Parts<Mpc>>();
    parts->model = s.model;
    parts->reference = self->reference.fn;
    parts->controller = std::make_unique<Mpc>(*s.model, s.gains(), parts->reference, settings);
    self->impl = std::shared_ptr<sim::Controller>(parts, parts->controller.get());
    self->keep_alive = parts;
    self->parts = parts;
    return self;
  }
};
using NonlinearMpcController = TickedMpcController<ocp::NonlinearMpc>;
using RtiMpcController = TickedMpcController<ocp::RtiMpc>;

/// The proposed controller with the sampled linear MPC (or LQR) as its vibration law. The law
/// must outlive the controller's copy of its as_law() function: both live in this struct.
struct LinearMpcParts {
  std::shared_ptr<const MagmasModel> model;
  PoseFn reference;
  std::unique_ptr<ocp::SampledVibrationLaw> law;
  std::unique_ptr<control::PaperMagmasController> controller;
};

/// magmas.LinearMpc.
struct LinearMpcController final : MpcController {
  std::shared_ptr<LinearMpcParts> parts;
  std::size_t tick_count() const override { return parts->law->solve_seconds().size(); }
  void diagnostics(py::dict& out, std::size_t before) const override {
    const ocp::SampledVibrationLaw& law = *parts->law;
    const control::ControllerDiagnostics& d = parts->controller->diagnostics();
    out["tick"] = law.solve_seconds().size() > before ? py::object(py::float_(law.solve_seconds().back()))
                                                       : py::object(py::none());
    out["lambda_ff"] = d.lambda_ff;
    out["delta_e"] = d.delta_e;
    out["xi"] = Eigen::VectorXd(d.xi);
    out["xi_d"] = Eigen::VectorXd(d.xi_d);
    out["failures"] = law.failures();
  }
};

template <class T>
void def_common(py::class_<T, Controller, std::shared_ptr<T>>& c) {
  c.def("step", &T::step, py::arg("t"), py::arg("q"), py::arg("qd"), py::arg("theta_ar") = py::none(),
        "One call of the C++ compute() (what simulate() does at every control tick) at time t (s) and\n"
        "the state q, qd (nq,) (rad, modal; rad/s, modal/s), theta_ar (k,) rad (default: every robot\n"
        "aligned with the load, thrust normal to it). Stateful: the controller advances (its ticks\n"
        "fall every 1/rate s; between them it applies its last plan). Returns a magmas.Command: tau (n,)\n"
        "N m, thrust (k,) N, attitude_rate (k,) rad/s; `last_step` then holds the call's diagnostics.")
      .def_property_readonly("last_step", [](const T& self) { return self.last_step; },
                             "Diagnostics of the last step(): wall_seconds (of the call), tick (the solve this\n"
                             "call made, or None between ticks), failures, and the controller's own fields.")
      .def("initial_state", &T::initial_state,
           "The state on the reference at t = 0, a dict q0, qd0 (nq,), theta_ar0 (k,) (System.simulate's\n"
           "keywords: simulate(T, controller=c, **c.initial_state())): the arm on xi_d(0)\n"
           "(inverse kinematics, `elbow` branch), rates from xi_d'(0), the load at the equilibrium of the\n"
           "feedforward (15), robots aligned (what the benchmark starts from).")
      .def("reference_pose", [](const T& self, double t) {
             const control::PoseReference r = self.reference.fn(t);
             py::dict d;
             d["pose"] = Eigen::VectorXd(r.pose);
             d["velocity"] = Eigen::VectorXd(r.velocity);
             d["acceleration"] = Eigen::VectorXd(r.acceleration);
             return d;
           }, py::arg("t"),
           "The end-effector reference xi_d(t): pose (x, y, theta) m, m, rad; velocity; acceleration.")
      .def_property_readonly("reference_kind", [](const T& self) { return self.reference.kind; },
                             "'eight', 'hold', 'plan' or 'callable'")
      .def("__repr__", [](const T& self) {
        return "<magmas." + self.name + " reference=" + self.reference.kind + ">";
      });
}

/// What NonlinearMpc and RtiMpc share in Python: def_common and the tick diagnostics.
template <class Mpc>
void def_ticked(py::class_<TickedMpcController<Mpc>, Controller, std::shared_ptr<TickedMpcController<Mpc>>>& c,
                const char* ticks_doc, const char* failures_doc, const char* rtf_doc, const char* origin_doc) {
  using T = TickedMpcController<Mpc>;
  def_common(c);
  c.def_property_readonly("ticks",
                          [](const T& self) {
                            py::list l;
                            for (const auto& k : self.mpc().ticks()) l.append(tick_dict(k));
                            return l;
                          },
                          ticks_doc)
      .def_property_readonly("failures", [](const T& self) { return self.mpc().failures(); }, failures_doc)
      .def_property_readonly("real_time_factor",
                             [](const T& self) {
                               return self.mpc().ticks().empty() ? std::numeric_limits<double>::quiet_NaN()
                                                                 : self.mpc().real_time_factor();
                             },
                             rtf_doc)
      .def_property_readonly("weights", [](const T& self) { return weights_from(self.mpc().settings().weights); },
                             "the tracking cost's weights in use (a dict)")
      .def_property_readonly("plan_origin", [](const T& self) { return self.mpc().plan_origin(); }, origin_doc)
      .def("reference_at", [](const T& self, double t) { return reference_dict(self.mpc().tracking(), *self.model, t); },
           py::arg("t"),
           "The tracking reference at t: q, qd (nq,) (the arm on xi_d, the load at the equilibrium (15)),\n"
           "tau (n,) N m, thrust_force (k, 2) N, thrust (k,) N (the feedforward holding it).");
}

const char* kReferenceDoc =
    "reference: what the arm tracks, the end-effector pose xi_d(t) = (x_e, y_e, theta_e) (m, m, rad):\n"
    "  None or 'eight': the paper's eight-shaped path around the system's control.nominal_pose\n"
    "  (the benchmark's); 'hold': that nominal pose, constant; a (3,) pose, constant; a PlanResult of\n"
    "  magmas.plan: the plan's end-effector path (its time 0 at t = 0, held at the end); a callable\n"
    "  t -> pose (3,) or (pose, velocity, acceleration) (calls Python at every evaluation).\n";

}  // namespace

void bind_ocp(py::module_& m) {
  // -------------------------------------------------------------------------------------------
  py::class_<PlanResult>(m, "PlanResult", R"doc(
The outcome of magmas.plan (ocp::PlanReport): the solver's status, the trajectory at the P
collocation points (P = N + 1 trapezoidal, 2N + 1 Hermite-Simpson) and the replay through the
simulator. Time series are (P, size) arrays; SI units, radians. A failed solve is a status, not an
exception: `success` False, `status` 'failure', `diagnosis` naming the largest violations.)doc")
      .def_property_readonly("status", [](const PlanResult& r) { return r.report.outcome; },
                             "'success', 'success_with_warnings' or 'failure' (solution.json's `outcome`)")
      .def_property_readonly("success", [](const PlanResult& r) { return r.report.solution.success; },
                             "Ipopt converged (Solve_Succeeded or Solved_To_Acceptable_Level)")
      .def_property_readonly("solver_status", [](const PlanResult& r) { return r.report.solution.status; },
                             "Ipopt's status message (solution.json's `status`)")
      .def_property_readonly("ipopt_status", [](const PlanResult& r) { return r.report.solution.ipopt_status; },
                             "Ipopt::ApplicationReturnStatus as int")
      .def_property_readonly("message",
                             [](const PlanResult& r) {
                               std::string s = r.report.solution.status;
                               if (!r.report.diagnosis.empty()) s += ": " + r.report.diagnosis;
                               for (const ocp::PlanWarning& w : r.report.warnings)
                                 s += "; warning (" + w.code + "): " + w.message;
                               return s;
                             },
                             "the solver's status, the diagnosis of a failure and the warnings, in one line")
      .def_property_readonly("diagnosis", [](const PlanResult& r) { return r.report.diagnosis; },
                             "after a failure: the largest constraint violations, named; empty on success")
      .def_property_readonly("warnings", &warnings_list, "list of dicts (code, message) (plan_warnings.hpp)")
      .def_property_readonly("largest_violations", &violations_list,
                             "after a failure: list of dicts (kind, name, time_begin, time_end, value, lower,\n"
                             "upper, amount, scaled, text), largest scaled first")
      .def_property_readonly("objective", [](const PlanResult& r) { return r.report.solution.objective; },
                             "the cost at the solution")
      .def_property_readonly("iterations", [](const PlanResult& r) { return r.report.solution.iterations; }, "Ipopt iterations")
      .def_property_readonly("solve_time_s", [](const PlanResult& r) { return r.report.solution.solve_time_s; },
                             "s, wall clock of Ipopt")
      .def_property_readonly("constraint_violation",
                             [](const PlanResult& r) { return r.report.solution.constraint_violation; },
                             "max |g - bounds| (unscaled)")
      .def_property_readonly("max_defect", [](const PlanResult& r) { return r.report.solution.max_defect; },
                             "max |defect| of the collocation constraints")
      .def_property_readonly("final_time", [](const PlanResult& r) { return r.report.solution.final_time; }, "T, s")
      .def_property_readonly("transcription",
                             [](const PlanResult& r) { return std::string(ocp::to_string(r.task.grid.transcription)); },
                             "'trapezoidal' or 'hermite-simpson'")
      .def_property_readonly("intervals", [](const PlanResult& r) { return r.task.grid.intervals; }, "N")
      .def_property_readonly("hessian",
                             [](const PlanResult& r) { return r.task.solver.exact_hessian ? "exact" : "limited-memory"; },
                             "the Lagrangian Hessian Ipopt used")
      .def_property_readonly("task_source", [](const PlanResult& r) { return r.task_source; },
                             "the task file, or '<dict>'")
      .def_property_readonly("grid_omega_h",
                             [](const PlanResult& r) {
                               ocp::PlanTask solved = r.task;
                               const double T = r.report.solution.final_time;
                               solved.grid.final_time = T > 0.0 ? T : r.task.grid.final_time;
                               return ocp::grid_omega_h(*r.model, solved);
                             },
                             "h omega_max of the grid (> 2: the highest mode is under-sampled)")
      .def_property_readonly("max_tip_deflection", [](const PlanResult& r) { return r.report.max_tip_deflection; },
                             "m, max |w(L)| over the points")
      .def_property_readonly("peak_thrust", [](const PlanResult& r) { return r.report.peak_thrust; },
                             "N, max over robots and points of |f_j|")
      .def_property_readonly("peak_thrust_per_robot", [](const PlanResult& r) { return r.report.peak_thrust_per_robot; },
                             "(k,) N, max over the points of each robot's |f_j|")
      .def_property_readonly("peak_torque", [](const PlanResult& r) { return r.report.peak_torque; },
                             "N m, max |tau_i| over joints and points")
      .def_property_readonly("thrust_max", [](const PlanResult& r) { return r.task.thrust_max; },
                             "(k,) N, the task's thrust bounds")
      .def_property_readonly("replayed", [](const PlanResult& r) { return r.report.replayed; },
                             "the plan was replayed through the simulator (only after a converged solve)")
      .def_property_readonly("replay_final_error",
                             [](const PlanResult& r) {
                               return r.report.replayed ? py::object(py::float_(r.report.replay.final_state_error))
                                                        : py::object(py::none());
                             },
                             "|x_sim(T) - x_N|_inf of the replay with the stabilising joint PD (None if not replayed)")
      .def_property_readonly("replay_max_tip_deflection_difference",
                             [](const PlanResult& r) {
                               return r.report.replayed
                                          ? py::object(py::float_(r.report.replay.max_tip_deflection_difference))
                                          : py::object(py::none());
                             },
                             "m, max |w_sim - w_plan| of that replay (None if not replayed)")
      .def_property_readonly("open_loop_final_error",
                             [](const PlanResult& r) {
                               return r.report.replayed ? py::object(py::float_(r.report.open_loop.final_state_error))
                                                        : py::object(py::none());
                             },
                             "the same, purely open loop (the arm holding the load is open-loop unstable)")
      .def_property_readonly("replay_status",
                             [](const PlanResult& r) {
                               return r.report.replayed
                                          ? py::object(py::str(sim::to_string(r.report.replay.simulation.status)))
                                          : py::object(py::none());
                             },
                             "the simulator's status of the closed-loop replay, or None if not replayed")
      // The trajectory.
      .def_property_readonly("t", [](const PlanResult& r) { return r.report.solution.time; }, "(P,) s")
      .def_property_readonly("q",
                             [](const PlanResult& r) {
                               return Eigen::MatrixXd(r.report.solution.states.topRows(r.model->nq()).transpose());
                             },
                             "(P, nq) [theta (rad), delta (modal)]")
      .def_property_readonly("qd",
                             [](const PlanResult& r) {
                               return Eigen::MatrixXd(r.report.solution.states.bottomRows(r.model->nq()).transpose());
                             },
                             "(P, nq) rates")
      .def_property_readonly("qdd",
                             [](const PlanResult& r) {
                               const int nq = r.model->nq();
                               return Eigen::MatrixXd(r.report.solution.outputs.middleRows(nq, nq).transpose());
                             },
                             "(P, nq) accelerations of the dynamics at the points")
      .def_property_readonly("tau",
                             [](const PlanResult& r) {
                               return Eigen::MatrixXd(r.report.solution.controls.topRows(r.model->n()).transpose());
                             },
                             "(P, n) joint torques, N m")
      .def_property_readonly("thrust_force",
                             [](const PlanResult& r) {
                               return Eigen::MatrixXd(
                                   r.report.solution.controls.bottomRows(2 * r.model->k()).transpose());
                             },
                             "(P, 2k) world-frame thrust forces (fx_1, fy_1, fx_2, ...), N")
      .def_property_readonly("thrust", [](const PlanResult& r) { return thrust_columns(r, false); },
                             "(P, k) thrust magnitudes lambda_j = |f_j|, N")
      .def_property_readonly("attitude", [](const PlanResult& r) { return thrust_columns(r, true); },
                             "(P, k) robot attitudes atan2(-fx, fy), rad")
      .def_property_readonly("u",
                             [](const PlanResult& r) {
                               const int n = r.model->n(), k = r.model->k();
                               const Eigen::MatrixXd lambda = thrust_columns(r, false);
                               Eigen::MatrixXd u(lambda.rows(), n + k);
                               u.leftCols(n) = r.report.solution.controls.topRows(n).transpose();
                               u.rightCols(k) = lambda;
                               return u;
                             },
                             "(P, nu) the module's u = [tau (N m); lambda (N)] (thrust along theta_ar = attitude)")
      .def_property_readonly("tip_position",
                             [](const PlanResult& r) {
                               const ocp::MagmasOutputs o(*r.model);
                               Eigen::MatrixXd p(r.report.solution.outputs.cols(), 2);
                               p.col(0) = output_row(r, o.tip_x);
                               p.col(1) = output_row(r, o.tip_y);
                               return p;
                             },
                             "(P, 2) deflected load tip x, y, m, world (the tip path)")
      .def_property_readonly("tip_angle", [](const PlanResult& r) { return output_row(r, ocp::MagmasOutputs(*r.model).tip_angle); },
                             "(P,) tangent angle of the deflected tip, rad")
      .def_property_readonly("tip_deflection",
                             [](const PlanResult& r) { return output_row(r, ocp::MagmasOutputs(*r.model).tip_deflection); },
                             "(P,) w(L), m (load frame)")
      .def_property_readonly("load_angle",
                             [](const PlanResult& r) { return output_row(r, ocp::MagmasOutputs(*r.model).load_angle); },
                             "(P,) rigid load angle theta_bar_l, rad")
      .def("__repr__", [](const PlanResult& r) {
        return "<magmas.PlanResult " + r.report.outcome + ", objective " + std::to_string(r.report.solution.objective) +
               ", " + std::to_string(r.report.solution.iterations) + " iterations>";
      });

  m.def(
      "plan",
      [](const System& s, const py::object& task, std::optional<int> intervals, std::optional<std::string> transcription,
         std::optional<std::string> hessian, std::optional<int> max_iterations, std::optional<double> tolerance,
         double replay_control_rate, const PlanResult* warm_start) {
        return plan(s, task, intervals, transcription, hessian, max_iterations, tolerance, replay_control_rate,
                    warm_start);
      },
      py::arg("system"), py::arg("task"), py::kw_only(), py::arg("intervals") = py::none(),
      py::arg("transcription") = py::none(), py::arg("hessian") = py::none(), py::arg("max_iterations") = py::none(),
      py::arg("tolerance") = py::none(), py::arg("replay_control_rate") = 2000.0,
      py::arg("warm_start") = py::none(),
      R"doc(
Optimal rest-to-rest load-tip trajectory (what `magmas plan` runs): direct collocation of the full
flexible dynamics, Ipopt, then a replay through the simulator.
task: a dict with the keys of a task file (experiments/tasks/*.yaml, schema in
  experiments/io/include/magmas/io/task_file.hpp), or the path of one. A bad key raises
  ValueError naming it (as the CLI), and so does a task the system cannot do (out of reach,
  thrust bounds that cannot hold the load, ...), before any solve.
intervals, transcription ('hermite-simpson' | 'trapezoidal'), hessian ('exact' |
  'limited-memory'), max_iterations, tolerance: override the task's (None: the task's; its own
  defaults 50, hermite-simpson, exact, 500, 1e-8).
replay_control_rate: Hz of the replay through the simulator (2000, as the CLI).
warm_start: a PlanResult of the same sizes (primal and multipliers).
Returns a PlanResult; a failed solve is its status, not an exception. The GIL is released.)doc");

  // -------------------------------------------------------------------------------------------
  {
    py::class_<LinearMpcController, Controller, std::shared_ptr<LinearMpcController>> c(m, "LinearMpc", (std::string(R"doc(
The paper's proposed controller (workspace control (12) of the arm) with its vibration law (19)
replaced by a sampled law of the linear deflection dynamics (16) (qp/sampled_vibration_law.hpp):
kind 'mpc' (linear MPC, thrust bounds, DARE terminal cost), 'dlqr' (its discrete LQR, saturated
by the plant) or 'lqr' (the continuous LQR gain of (19) sampled at `rate`; at 1000 Hz the paper's
controller 1). What `magmas bench lqr-vs-mpc` calls mpc, dlqr, lqr. Gains: the system's control:.
)doc") + kReferenceDoc + R"doc(rate: Hz of the law; horizon: N steps; max_iterations: active-set changes per solve;
delay_steps: 0 or 1; rate_limit: N/s (inf: off); tip_deflection_max: m, soft bound on |w(L)| (inf: off);
soft_linear_weight, soft_quadratic_weight: its penalty (per m, per m^2).)doc").c_str());
    c.def(py::init([](const System& s, const py::object& reference, const std::string& kind, double rate, int horizon,
                      int max_iterations, int delay_steps, double rate_limit, double tip_deflection_max,
                      double soft_linear_weight, double soft_quadratic_weight) {
            ocp::SampledLawSettings ls;
            if (kind == "mpc") ls.kind = ocp::SampledLawSettings::Kind::kMpc;
            else if (kind == "dlqr") ls.kind = ocp::SampledLawSettings::Kind::kDiscreteLqr;
            else if (kind == "lqr") ls.kind = ocp::SampledLawSettings::Kind::kLqr;
            else throw InputError("LinearMpc: kind: expected mpc, dlqr or lqr, found '" + kind + "'");
            ls.rate = rate;
            ls.horizon = horizon;
            ls.max_iterations = max_iterations;
            ls.delay_steps = delay_steps;
            ls.rate_limit = rate_limit;
            ls.tip_deflection_max = tip_deflection_max;
            ls.soft_linear_weight = soft_linear_weight;
            ls.soft_quadratic_weight = soft_quadratic_weight;
            if (auto e = ls.validate()) throw InputError("LinearMpc: " + *e);
            auto self = std::make_shared<LinearMpcController>();
            self->init_common(s, make_reference(s, reference), s.gains().elbow, "LinearMpc");
            auto parts = std::make_shared<LinearMpcParts>();
            parts->model = s.model;
            parts->reference = self->reference.fn;
            parts->law = std::make_unique<ocp::SampledVibrationLaw>(*s.model, s.gains(), ls);
            parts->controller = std::make_unique<control::PaperMagmasController>(
                *s.model, s.gains(), control::PaperController::kProposed, parts->reference);
            parts->controller->set_vibration_law(parts->law->as_law());
            self->impl = std::shared_ptr<sim::Controller>(parts, parts->controller.get());
            self->keep_alive = parts;
            self->parts = parts;
            return self;
          }),
          py::arg("system"), py::arg("reference") = py::none(), py::kw_only(), py::arg("kind") = "mpc",
          py::arg("rate") = ocp::SampledLawSettings{}.rate, py::arg("horizon") = ocp::SampledLawSettings{}.horizon,
          py::arg("max_iterations") = ocp::SampledLawSettings{}.max_iterations,
          py::arg("delay_steps") = ocp::SampledLawSettings{}.delay_steps, py::arg("rate_limit") = kInf,
          py::arg("tip_deflection_max") = kInf,
          py::arg("soft_linear_weight") = ocp::SampledLawSettings{}.soft_linear_weight,
          py::arg("soft_quadratic_weight") = ocp::SampledLawSettings{}.soft_quadratic_weight);
    def_common(c);
    c.def_property_readonly(
         "kind", [](const LinearMpcController& self) { return std::string(ocp::to_string(self.parts->law->settings().kind)); },
         "'mpc', 'dlqr' or 'lqr'")
        .def_property_readonly("solve_seconds", [](const LinearMpcController& self) { return self.parts->law->solve_seconds(); },
                               "s per tick of the law (wall)")
        .def_property_readonly("qp_iterations", [](const LinearMpcController& self) { return self.parts->law->qp_iterations(); },
                               "active-set changes summed over the ticks (mpc)")
        .def_property_readonly("failures", [](const LinearMpcController& self) { return self.parts->law->failures(); },
                               "mpc ticks that fell back to the saturated LQR")
        .def_property_readonly("max_slack", [](const LinearMpcController& self) { return self.parts->law->max_slack(); },
                               "m, largest slack of the soft tip bound over the ticks")
        .def_property_readonly("rate_relaxed", [](const LinearMpcController& self) { return self.parts->law->rate_relaxed(); },
                               "ticks whose rate window missed the thrust box")
        .def_property_readonly("gain", [](const LinearMpcController& self) { return self.parts->law->gain(); },
                               "(k, 2m) the LQR gain of the lqr / dlqr kinds (empty for mpc)")
        .def_property_readonly("lqr_gain", [](const LinearMpcController& self) { return self.parts->controller->lqr_gain(); },
                               "(k, 2m) the continuous LQR gain of (19)")
        .def_property_readonly("terminal_cost",
                               [](const LinearMpcController& self) {
                                 const ocp::LinearMpc* mpc = self.parts->law->mpc();
                                 return mpc ? mpc->terminal_cost() : Eigen::MatrixXd();
                               },
                               "(2m, 2m) the DARE solution P of the mpc kind (empty otherwise)")
        .def_property_readonly("thrust_min", [](const LinearMpcController& self) { return self.parts->controller->thrust_min(); }, "(k,) N")
        .def_property_readonly("thrust_max", [](const LinearMpcController& self) { return self.parts->controller->thrust_max(); }, "(k,) N");
  }

  // -------------------------------------------------------------------------------------------
  {
    const ocp::NmpcSettings d;
    py::class_<NonlinearMpcController, Controller, std::shared_ptr<NonlinearMpcController>> c(m, "NonlinearMpc", (std::string(R"doc(
Nonlinear MPC of the whole MAGMaS (ocp/nonlinear_mpc.hpp): every 1/rate s, receding-horizon direct
collocation of the full flexible model from the measured state, Ipopt, thrust-norm bounds and
torque limits; between ticks the plan's controls plus a joint PD (inner_kp, inner_kd) on the
predicted joints. It replaces the whole controller (arm and thrust). Gains: the system's control:.
)doc") + kReferenceDoc + R"doc(rate, control_rate: Hz; horizon: s; intervals: N; transcription; max_iterations,
tolerance: Ipopt per tick; warm_duals; weights: a dict of some of joint_angle, joint_rate, torque,
vibration_scale, terminal_factor; elbow: IK branch (None: the system's control.elbow); delay_ticks: 0 or 1.)doc").c_str());
    c.def(py::init([](const System& s, const py::object& reference, double rate, double control_rate, double horizon,
                      int intervals, const std::string& transcription, int max_iterations, double tolerance,
                      bool warm_duals, double inner_kp, double inner_kd, const std::optional<py::dict>& weights,
                      std::optional<int> elbow, int delay_ticks) {
            ocp::NmpcSettings ns;
            ns.rate = rate;
            ns.control_rate = control_rate;
            ns.horizon = horizon;
            ns.intervals = intervals;
            ns.transcription = parse_transcription(transcription, "NonlinearMpc: transcription");
            ns.max_iterations = max_iterations;
            ns.tolerance = tolerance;
            ns.warm_duals = warm_duals;
            ns.inner = ocp::ReplayFeedback{inner_kp, inner_kd};
            ns.weights = weights_to(weights, "NonlinearMpc");
            ns.elbow = elbow.value_or(s.gains().elbow);
            ns.delay_ticks = delay_ticks;
            return NonlinearMpcController::make(s, reference, ns, "NonlinearMpc");
          }),
          py::arg("system"), py::arg("reference") = py::none(), py::kw_only(), py::arg("rate") = d.rate,
          py::arg("control_rate") = d.control_rate, py::arg("horizon") = d.horizon, py::arg("intervals") = d.intervals,
          py::arg("transcription") = "hermite-simpson", py::arg("max_iterations") = d.max_iterations,
          py::arg("tolerance") = d.tolerance, py::arg("warm_duals") = d.warm_duals, py::arg("inner_kp") = d.inner.kp,
          py::arg("inner_kd") = d.inner.kd, py::arg("weights") = py::none(), py::arg("elbow") = py::none(),
          py::arg("delay_ticks") = d.delay_ticks);
    def_ticked(c,
               "one dict per solve: time, solve_seconds, ipopt_seconds, iterations, success,\n"
               "thrust_bound_violation (N), status",
               "ticks whose solve failed (the previous plan kept)",
               "median solve time x rate (> 1: slower than real time; nan before any tick)",
               "s, the simulation time of the applied plan's time 0");
    c.def_property_readonly("solve_seconds", [](const NonlinearMpcController& self) { return self.mpc().solve_seconds(); },
                            "s per solve (wall), one per tick");
  }

  // -------------------------------------------------------------------------------------------
  {
    const ocp::RtiSettings d;
    py::class_<RtiMpcController, Controller, std::shared_ptr<RtiMpcController>> c(m, "RtiMpc", (std::string(R"doc(
Real-time-iteration nonlinear MPC (ocp/rti_mpc.hpp; Diehl, Bock, Schloeder 2005) on the nonlinear
MPC's NLP, trapezoidal collocation: one QP per tick (preparation, then feedback), Gauss-Newton
Hessian; the first tick iterates to convergence from the reference. It replaces the whole
controller (arm and thrust). Gains: the system's control:.
)doc") + kReferenceDoc + R"doc(rate, control_rate: Hz; horizon: s; intervals: N; weights: as NonlinearMpc's; inner_kp,
inner_kd: joint PD between ticks; elbow (None: control.elbow); delay_ticks: 0 or 1;
initial_iterations, initial_tolerance: the first tick's SQP; qp_max_iterations (0: default);
tip_deflection_max: m, soft bound on |w(L)| (inf: off), soft_linear_weight, soft_quadratic_weight;
rate_limit: N/s on each thrust magnitude (inf: off).)doc").c_str());
    c.def(py::init([](const System& s, const py::object& reference, double rate, double control_rate, double horizon,
                      int intervals, const std::optional<py::dict>& weights, double inner_kp, double inner_kd,
                      std::optional<int> elbow, int delay_ticks, int initial_iterations, double initial_tolerance,
                      int qp_max_iterations, double tip_deflection_max, double soft_linear_weight,
                      double soft_quadratic_weight, double rate_limit) {
            ocp::RtiSettings rs;
            rs.rate = rate;
            rs.control_rate = control_rate;
            rs.horizon = horizon;
            rs.intervals = intervals;
            rs.weights = weights_to(weights, "RtiMpc");
            rs.inner = ocp::ReplayFeedback{inner_kp, inner_kd};
            rs.elbow = elbow.value_or(s.gains().elbow);
            rs.delay_ticks = delay_ticks;
            rs.initial_iterations = initial_iterations;
            rs.initial_tolerance = initial_tolerance;
            rs.qp_max_iterations = qp_max_iterations;
            rs.tip_deflection_max = tip_deflection_max;
            rs.soft_linear_weight = soft_linear_weight;
            rs.soft_quadratic_weight = soft_quadratic_weight;
            rs.rate_limit = rate_limit;
            return RtiMpcController::make(s, reference, rs, "RtiMpc");
          }),
          py::arg("system"), py::arg("reference") = py::none(), py::kw_only(), py::arg("rate") = d.rate,
          py::arg("control_rate") = d.control_rate, py::arg("horizon") = d.horizon, py::arg("intervals") = d.intervals,
          py::arg("weights") = py::none(), py::arg("inner_kp") = d.inner.kp, py::arg("inner_kd") = d.inner.kd,
          py::arg("elbow") = py::none(), py::arg("delay_ticks") = d.delay_ticks,
          py::arg("initial_iterations") = d.initial_iterations, py::arg("initial_tolerance") = d.initial_tolerance,
          py::arg("qp_max_iterations") = d.qp_max_iterations, py::arg("tip_deflection_max") = kInf,
          py::arg("soft_linear_weight") = d.soft_linear_weight, py::arg("soft_quadratic_weight") = d.soft_quadratic_weight,
          py::arg("rate_limit") = kInf);
    def_ticked(c,
               "one dict per tick: time, preparation_seconds, feedback_seconds, qp_iterations,\n"
               "success, max_slack (m), status",
               "ticks whose QP failed", "median (preparation + feedback) time x rate (nan before any tick)",
               "s, the simulation time of the current iterate's time 0");
    c.def_property_readonly(
        "preparation_times",
        [](const RtiMpcController& self) {
          const ocp::RtiPreparationTimes& p = self.mpc().preparation_times();
          py::dict dd;
          dd["reference"] = p.reference;
          dd["linearise"] = p.linearise;
          dd["build_qp"] = p.build_qp;
          dd["condense"] = p.condense;
          return dd;
        },
        "s of the last preparation: reference (and shift), linearise, build_qp, condense");
  }
}

}  // namespace magmas::python

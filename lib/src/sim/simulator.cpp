// Simulator of the planar MAGMaS; contracts in magmas/sim/simulator.hpp.
#include "magmas/sim/simulator.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/actuator_limits.hpp"
#include "magmas/model/dynamics.hpp"

namespace magmas::sim {

namespace {

void require_size(const char* what, Eigen::Index got, Eigen::Index expected, const char* meaning) {
  if (got != expected)
    throw InputError(std::string(what) + " has size " + std::to_string(got) + ", expected " +
                     std::to_string(expected) + " (" + meaning + ")");
}

void require_finite(const std::string& what, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw InputError(what + "[" + std::to_string(i) + "] = " + format_number(v[i]) + ": expected a finite number");
}

// Name of generalized coordinate i (0-based) of q: theta_1..n, delta_1..m.
std::string coordinate_name(int n, int i) {
  return i < n ? "theta_" + std::to_string(i + 1) : "delta_" + std::to_string(i - n + 1);
}

using ConstRef = ConstVectorRef<double>;

// Width of the CSV log's summary comment line (written at the start, filled at the end).
constexpr std::size_t kSummaryWidth = 240;

// Energies of the model at (q, qdot), through the model's energy functions
// (kinetic from the velocities, not from M: an independent path).
Energies energies_of(const MagmasModel& model, MagmasData<double>& data, const ConstRef& q, const ConstRef& qdot) {
  Energies e;
  e.kinetic = kinetic_energy<double>(model, data, q, qdot);
  e.gravity = potential_gravity<double>(model, data, q);
  e.elastic = potential_elastic(model, q);
  return e;
}

}  // namespace

SimState SimState::zero(const MagmasModel& model) {
  SimState s;
  s.q = Eigen::VectorXd::Zero(model.nq());
  s.qdot = Eigen::VectorXd::Zero(model.nq());
  s.theta_ar = Eigen::VectorXd::Zero(model.k());
  return s;
}

Command Command::zero(const MagmasModel& model) {
  Command u;
  u.tau = Eigen::VectorXd::Zero(model.n());
  u.thrust = Eigen::VectorXd::Zero(model.k());
  u.attitude_rate = Eigen::VectorXd::Zero(model.k());
  return u;
}

const char* to_string(SimulationStatus s) {
  switch (s) {
    case SimulationStatus::kSuccess: return "success";
    case SimulationStatus::kNonFinite: return "non-finite state";
    case SimulationStatus::kBlowUp: return "blow-up";
    case SimulationStatus::kIntegratorFailure: return "integrator failure";
    case SimulationStatus::kInaccurate: return "inaccurate";
  }
  return "unknown";
}

const char* to_string(IntegratorKind k) {
  switch (k) {
    case IntegratorKind::kRk4: return "rk4";
    case IntegratorKind::kAdaptive: return "adaptive";
    case IntegratorKind::kSemiImplicit: return "semi-implicit";
  }
  return "unknown";
}

long SaturationStats::total_ticks() const {
  long s = 0;
  for (long v : torque_ticks) s += v;
  for (long v : thrust_ticks) s += v;
  return s;
}

ValidationError SimulationOptions::validate(const MagmasModel& model) const {
  auto bad = [](const std::string& key, double v, const char* what) {
    return "SimulationOptions." + key + " = " + format_number(v) + ": expected " + what;
  };
  if (!(duration > 0.0 && std::isfinite(duration))) return bad("duration", duration, "a positive time in s");
  if (!(dt > 0.0 && std::isfinite(dt))) return bad("dt", dt, "a positive step in s");
  if (!(control_rate > 0.0 && std::isfinite(control_rate))) return bad("control_rate", control_rate, "a positive rate in Hz");
  if (!(log_rate > 0.0 && std::isfinite(log_rate))) return bad("log_rate", log_rate, "a positive rate in Hz");
  if (!(max_abs_state > 0.0)) return bad("max_abs_state", max_abs_state, "a positive bound");
  if (!(max_abs_energy > 0.0)) return bad("max_abs_energy", max_abs_energy, "a positive bound in J");
  if (!(progress_interval > 0.0)) return bad("progress_interval", progress_interval, "a positive time in s");
  if (!(max_step_omega > 0.0 && std::isfinite(max_step_omega)))
    return bad("max_step_omega", max_step_omega, "a positive number (dt * omega_max)");
  if (!(energy_tolerance > 0.0)) return bad("energy_tolerance", energy_tolerance, "a positive relative tolerance");
  if (auto e = adaptive.validate()) return e;
  for (std::size_t i = 0; i < pulses.size(); ++i) {
    const auto& p = pulses[i];
    const std::string key = "pulses[" + std::to_string(i) + "]";
    if (!(p.position >= 0.0 && p.position <= model.load_length()))
      return bad(key + ".position", p.position, "a load position in [0, L] m");
    if (!p.force.allFinite()) return bad(key + ".force", p.force.norm(), "a finite force in N");
    if (!std::isfinite(p.start)) return bad(key + ".start", p.start, "a finite time in s");
    if (!(p.duration > 0.0 && std::isfinite(p.duration))) return bad(key + ".duration", p.duration, "a positive time in s");
  }
  return std::nullopt;
}

Energies compute_energies(const MagmasModel& model, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
  require_size("compute_energies: q", q.size(), model.nq(), "n + m");
  require_size("compute_energies: qdot", qdot.size(), model.nq(), "n + m");
  MagmasData<double> data(model);
  return energies_of(model, data, q, qdot);
}

double highest_frequency(const MagmasModel& model, const Eigen::VectorXd& q) {
  require_size("highest_frequency: q", q.size(), model.nq(), "n + m");
  const int nq = model.nq(), n = model.n(), m = model.m();
  if (m == 0) return 0.0;  // the arm alone has no stiffness (gravity's is neglected)
  MagmasData<double> data(model);
  compute_mass_matrix<double>(model, data, q);
  const Eigen::LLT<Eigen::MatrixXd> llt(data.mass_matrix);
  Eigen::MatrixXd KD = Eigen::MatrixXd::Zero(nq, 2 * nq);  // [K, D]
  KD.block(n, n, m, m).diagonal() = model.stiffness_diag();
  KD.block(n, nq + n, m, m).diagonal() = model.damping_diag();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * nq, 2 * nq);
  A.topRightCorner(nq, nq).setIdentity();
  A.bottomRows(nq) = -llt.solve(KD);
  return Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
}

// ---------------------------------------------------------------------------

struct Simulator::Impl {
  const MagmasModel& model;
  SimulationOptions opt;
  int n, m, k, nq, nx;
  MagmasData<double> data;
  Rk4<> rk4;
  DormandPrince45<> dp;
  // x = [q (nq); qdot (nq); theta_ar (k); W_in; W_d]
  Eigen::VectorXd x, x_prev;
  Eigen::VectorXd u_applied;  // [tau (n); lambda (k)]
  Eigen::VectorXd attitude_rate;
  Eigen::VectorXd tau_ext;
  std::vector<char> pulse_active;
  bool any_pulse_active = false;
  Command cmd;
  Command applied;  // cmd after saturation (what u_applied and attitude_rate hold), for the observer
  SimState view;
  std::vector<char> tau_sat, thrust_sat;
  long evaluations = 0;
  const MagmasData<double>* tick_terms = nullptr;  // the controller's terms at the last tick's state (RK4 only)
  // Semi-implicit integrator (simulator.hpp): the modal blocks P + h/2 D + h^2/4 K of the
  // step sizes in use (a few: dt, dt/2 and the shortened steps before break points), and work.
  struct CachedBlock {
    double h = 0.0;
    ModalBlock block;
  };
  std::vector<CachedBlock> blocks;
  std::size_t next_block = 0;
  Eigen::VectorXd q0, v0, vbar, modal_extra;

  Impl(const MagmasModel& mdl, SimulationOptions o)
      : model(mdl),
        opt(std::move(o)),
        n(mdl.n()),
        m(mdl.m()),
        k(mdl.k()),
        nq(mdl.nq()),
        nx(2 * mdl.nq() + mdl.k() + 2),
        data(mdl),
        rk4(nx),
        dp(nx, opt.adaptive),
        x(nx),
        x_prev(nx),
        u_applied(mdl.nu()),
        attitude_rate(mdl.k()),
        tau_ext(mdl.nq()),
        pulse_active(opt.pulses.size(), 0),
        cmd(Command::zero(mdl)),
        applied(Command::zero(mdl)),
        view(SimState::zero(mdl)),
        tau_sat(mdl.n(), 0),
        thrust_sat(mdl.k(), 0),
        q0(mdl.nq()),
        v0(mdl.nq()),
        vbar(mdl.nq()),
        modal_extra(mdl.m()) {}

  // The ModalBlock of step h (cached; a step within 1e-10 h of a cached one reuses it).
  const ModalBlock& block_for(double h) {
    for (const auto& c : blocks)
      if (std::abs(c.h - h) <= 1e-10 * h) return c.block;
    for (int i = 0; i < m; ++i) modal_extra(i) = 0.5 * h * model.damping_diag()(i) + 0.25 * h * h * model.stiffness_diag()(i);
    constexpr std::size_t kCached = 6;
    if (blocks.size() < kCached) {
      blocks.push_back({h, ModalBlock::build(model.moments(), modal_extra)});
      return blocks.back().block;
    }
    CachedBlock& c = blocks[next_block];
    next_block = (next_block + 1) % kCached;
    c.h = h;
    c.block = ModalBlock::build(model.moments(), modal_extra);
    return c.block;
  }

  // tau_ext = the active pulses' generalised force; requires forward_kinematics(q) in data.
  void add_pulse_forces() {
    tau_ext.setZero();
    if (any_pulse_active)
      for (std::size_t p = 0; p < opt.pulses.size(); ++p)
        if (pulse_active[p]) {
          const ForcePulse& pu = opt.pulses[p];
          kin::add_load_point_force_from_kinematics(model, data, pu.position, pu.force.x(), pu.force.y(), tau_ext);
        }
  }

  // What the right-hand side reads of a controller's terms at the tick's state
  // (Controller::state_terms): the kinematics the pulses and the structured solve use, the arm
  // block of M, C qdot, g, B.
  void use_state_terms(const MagmasData<double>& src) {
    data.d_load = src.d_load;
    data.delta = src.delta;
    data.cos_l = src.cos_l;
    data.sin_l = src.sin_l;
    data.mass_matrix.topLeftCorner(n, n).triangularView<Eigen::Upper>() = src.mass_matrix.topLeftCorner(n, n);
    data.coriolis = src.coriolis;
    data.gravity = src.gravity;
    data.input_matrix = src.input_matrix;
  }

  // Soft force f (dynamics.hpp, kin::soft_force_from_kinematics) at (q, qd, th) into data.rhs,
  // the arm block of M into data.mass_matrix, the pulses' tau_ext into tau_ext.
  template <int kN, typename Q, typename Qd, typename Th>
  void soft_force(const Q& q, const Qd& qd, const Th& th) {
    ++evaluations;
    forward_kinematics<double, kN>(model, data, q, qd);
    add_pulse_forces();
    kin::arm_mass_block_from_kinematics<double, kN>(model, data);
    kin::soft_force_from_kinematics<double, kN>(model, data, u_applied, th, tau_ext);
  }

  // data.qddot = Mt(h)^-1 [data.rhs - K (delta0 + h/2 deltadot0) - D deltadot0] (q0, v0 the step's start).
  template <int kN>
  void implicit_solve(double h) {
    for (int i = 0; i < m; ++i)
      data.rhs(n + i) -= model.stiffness_diag()(i) * (q0(n + i) + 0.5 * h * v0(n + i)) + model.damping_diag()(i) * v0(n + i);
    if (!kin::structured_solve_from_kinematics<double, kN>(model, data, block_for(h), data.qddot))
      throw NumericalError("semi-implicit step: the modified mass matrix is not positive definite");
  }

  // One semi-implicit step of size h from x (simulator.hpp, "Semi-implicit integrator").
  template <int kN>
  void semi_implicit_step(double h) {
    q0 = x.segment(0, nq);
    v0 = x.segment(nq, nq);
    auto q = x.segment(0, nq);
    auto v = x.segment(nq, nq);
    auto th = x.segment(2 * nq, k);
    // Predictor: half step, soft force at the start.
    const double hh = 0.5 * h;
    soft_force<kN>(q, v, th);
    implicit_solve<kN>(hh);
    v = v0 + hh * data.qddot;
    q = q0 + (0.5 * hh) * (v0 + v);
    th += hh * attitude_rate;
    // Full step, soft force at the midpoint.
    soft_force<kN>(q, v, th);
    implicit_solve<kN>(h);
    v = v0 + h * data.qddot;
    q = q0 + (0.5 * h) * (v0 + v);
    th += hh * attitude_rate;
    vbar = 0.5 * (v0 + v);
    double power = tau_ext.dot(vbar);
    for (int c = 0; c < n + k; ++c) {
      const double uc = u_applied[c];
      if (uc != 0.0) power += uc * data.input_matrix.col(c).dot(vbar);
    }
    double diss = 0.0;
    for (int i = 0; i < m; ++i) diss += model.damping_diag()(i) * vbar(n + i) * vbar(n + i);
    x(nx - 2) += h * power;
    x(nx - 1) += h * diss;
  }

  // Steps of h from t0 to exactly t1, as Rk4::integrate. Returns the number of steps.
  long semi_implicit_integrate(double t0, double t1, double h) {
    switch (n) {  // the fixed-size paths of forward_dynamics for the usual arms
      case 3: return semi_implicit_integrate_n<3>(t0, t1, h);
      default: return semi_implicit_integrate_n<-1>(t0, t1, h);
    }
  }
  template <int kN>
  long semi_implicit_integrate_n(double t0, double t1, double h) {
    long steps = 0;
    double t = t0;
    while (t < t1) {
      const bool last = t + h * (1.0 + 1e-9) >= t1;
      const double hs = last ? t1 - t : h;
      semi_implicit_step<kN>(hs);
      t = last ? t1 : t + hs;
      ++steps;
    }
    return steps;
  }

  // x' = f(t, x); see the file comment of simulator.hpp for the work terms.
  void rhs(double, const Eigen::VectorXd& xs, Eigen::VectorXd& xd) {
    switch (n) {  // the fixed-size paths of forward_dynamics for the usual arms
      case 2: return rhs_n<2>(xs, xd);
      case 3: return rhs_n<3>(xs, xd);
      case 4: return rhs_n<4>(xs, xd);
      default: return rhs_n<-1>(xs, xd);
    }
  }
  // forward_dynamics (the same kin:: calls, so the same numbers) without the size and
  // finiteness checks of u and tau_ext, which the simulator makes when it sets them.
  template <int kN>
  void rhs_n(const Eigen::VectorXd& xs, Eigen::VectorXd& xd) {
    const auto q = xs.segment(0, nq);
    const auto qd = xs.segment(nq, nq);
    const auto th = xs.segment(2 * nq, k);
    // RK4's first stage after a tick is at the state the controller has just seen: its terms
    // (Controller::state_terms), if it offers them, instead of computing them again.
    const MagmasData<double>* shared = &xs == &x ? tick_terms : nullptr;
    tick_terms = nullptr;  // only the first evaluation after the tick is at the tick's state
    if (shared != nullptr) {
      ++evaluations;
      use_state_terms(*shared);
      add_pulse_forces();
      kin::assemble_soft_force<double, kN>(model, data, u_applied, tau_ext);
    } else {
      magmas::detail::check_argument(th, k, "forward_dynamics", "theta_ar");
      soft_force<kN>(q, qd, th);  // counts the evaluation
    }
    for (int i = 0; i < m; ++i)
      data.rhs(n + i) = data.rhs(n + i) - model.stiffness_diag()(i) * q(n + i) - model.damping_diag()(i) * qd(n + i);
    if (!kin::structured_solve_from_kinematics<double, kN>(model, data, model.modal_block(), data.qddot))
      throw NumericalError("forward_dynamics: the mass matrix M(q) is not positive definite");
    xd.segment(0, nq) = qd;
    xd.segment(nq, nq) = data.qddot;
    xd.segment(2 * nq, k) = attitude_rate;
    // Input power (B u + tau_ext)^T qdot; plain loops: for these tiny sizes
    // Eigen's dynamic-size GEMV call costs more than the arithmetic.
    double power = tau_ext.dot(qd);
    const int nu = n + k;
    for (int c = 0; c < nu; ++c) {
      const double uc = u_applied[c];
      if (uc != 0.0) power += uc * data.input_matrix.col(c).dot(qd);
    }
    xd(2 * nq + k) = power;
    double diss = 0.0;
    for (int i = 0; i < m; ++i) diss += model.damping_diag()(i) * qd(n + i) * qd(n + i);
    xd(2 * nq + k + 1) = diss;
  }

  void fill_view(double t) {
    view.t = t;
    view.q = x.segment(0, nq);
    view.qdot = x.segment(nq, nq);
    view.theta_ar = x.segment(2 * nq, k);
  }

  Energies energies_at_x() { return energies_of(model, data, x.segment(0, nq), x.segment(nq, nq)); }

  // Controller tick at t: new command, checked and saturated into u_applied
  // (and `applied`), then shown to the observer.
  void tick(double t, Controller& controller, SaturationStats& sat, Observer* observer) {
    fill_view(t);
    controller.compute(t, view, cmd);
    tick_terms = opt.integrator == IntegratorKind::kRk4 ? controller.state_terms(model) : nullptr;
    require_size("Controller::compute: command tau", cmd.tau.size(), n, "one torque per joint");
    require_size("Controller::compute: command thrust", cmd.thrust.size(), k, "one thrust per aerial robot");
    require_size("Controller::compute: command attitude_rate", cmd.attitude_rate.size(), k,
                 "one attitude rate per aerial robot");
    for (int j = 0; j < n; ++j) {
      const double v = cmd.tau[j];
      if (!std::isfinite(v))
        throw InputError("Controller::compute at t = " + format_number(t) + " s: tau[" + std::to_string(j) + "] = " + format_number(v) +
                         ", expected a finite torque");
      const double a = saturate_input(model, j, v);
      tau_sat[j] = a != v ? 1 : 0;
      if (tau_sat[j]) ++sat.torque_ticks[j];
      u_applied[j] = a;
      applied.tau[j] = a;
    }
    for (int r = 0; r < k; ++r) {
      const double v = cmd.thrust[r];
      const double a = cmd.attitude_rate[r];
      if (!std::isfinite(v) || !std::isfinite(a))
        throw InputError("Controller::compute at t = " + format_number(t) + " s: thrust[" + std::to_string(r) + "] = " + format_number(v) +
                         ", attitude_rate[" + std::to_string(r) + "] = " + format_number(a) + ", expected finite values");
      const double lambda = saturate_input(model, n + r, v);
      thrust_sat[r] = lambda != v ? 1 : 0;
      if (thrust_sat[r]) ++sat.thrust_ticks[r];
      u_applied[n + r] = lambda;
      applied.thrust[r] = lambda;
      attitude_rate[r] = a;
      applied.attitude_rate[r] = a;
    }
    if (observer != nullptr) observer->on_tick(t, view, cmd, applied);
  }

  void write_header(std::ostream& os) const {
    os << "t";
    for (int i = 1; i <= nq; ++i) os << ",q" << i;
    for (int i = 1; i <= nq; ++i) os << ",qd" << i;
    for (int r = 1; r <= k; ++r) os << ",theta_ar" << r;
    for (int j = 1; j <= n; ++j) os << ",tau_cmd" << j;
    for (int r = 1; r <= k; ++r) os << ",thrust_cmd" << r;
    for (int r = 1; r <= k; ++r) os << ",rate_cmd" << r;
    for (int j = 1; j <= n; ++j) os << ",tau" << j;
    for (int r = 1; r <= k; ++r) os << ",thrust" << r;
    os << ",w_tip,pe_x,pe_y,theta_e,tip_x,tip_y,theta_tip,kinetic,gravity,elastic,total,work_in,work_damping\n";
  }

  // One CSV row at time t for the current x (computes kinematics and energies).
  Energies write_row(std::ostream& os, double t) {
    const Energies e = energies_at_x();
    char buf[40];
    auto put = [&](double v) {
      const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 12);
      os << ',';
      os.write(buf, r.ptr - buf);
    };
    {
      const auto r = std::to_chars(buf, buf + sizeof buf, t, std::chars_format::general, 12);
      os.write(buf, r.ptr - buf);
    }
    for (int i = 0; i < nx - 2; ++i) put(x[i]);
    for (int j = 0; j < n; ++j) put(cmd.tau[j]);
    for (int r = 0; r < k; ++r) put(cmd.thrust[r]);
    for (int r = 0; r < k; ++r) put(cmd.attitude_rate[r]);
    for (int i = 0; i < n + k; ++i) put(u_applied[i]);
    const ConstRef q = x.segment(0, nq);
    const Eigen::Vector3d pe = end_effector_pose<double>(model, data, q);
    const Eigen::Vector3d tip = load_tip_pose<double>(model, data, q);
    put(tip_deflection(model, q));
    for (int i = 0; i < 3; ++i) put(pe[i]);
    for (int i = 0; i < 3; ++i) put(tip[i]);
    put(e.kinetic);
    put(e.gravity);
    put(e.elastic);
    put(e.total());
    put(x[nx - 2]);
    put(x[nx - 1]);
    os << '\n';
    return e;
  }

  // First coordinate of x violating finiteness or the bound; empty if none.
  std::optional<std::string> check_state(double bound, bool finite_only) const {
    for (int i = 0; i < nx; ++i) {
      const double v = x[i];
      const bool nonfinite = !std::isfinite(v);
      const bool big = !finite_only && i < 2 * nq && std::abs(v) > bound;
      if (!nonfinite && !big) continue;
      std::string name;
      if (i < nq) name = "q[" + std::to_string(i) + "] (" + coordinate_name(n, i) + ")";
      else if (i < 2 * nq) name = "qdot[" + std::to_string(i - nq) + "] (" + coordinate_name(n, i - nq) + " rate)";
      else if (i < 2 * nq + k) name = "theta_ar[" + std::to_string(i - 2 * nq) + "]";
      else name = i == nx - 2 ? "work_in" : "work_damping";
      return name + " = " + format_number(v);
    }
    return std::nullopt;
  }
};

Simulator::Simulator(const MagmasModel& model, SimulationOptions options) {
  require_valid(options.validate(model));
  impl_ = std::make_unique<Impl>(model, std::move(options));
}
Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;

const SimulationOptions& Simulator::options() const { return impl_->opt; }

SimulationResult Simulator::run(const SimState& initial, Controller& controller, Observer* observer) {
  Impl& s = *impl_;
  const auto wall0 = std::chrono::steady_clock::now();
  require_size("initial state q", initial.q.size(), s.nq, "n + m: joint angles then modal coordinates");
  require_size("initial state qdot", initial.qdot.size(), s.nq, "n + m");
  require_size("initial state theta_ar", initial.theta_ar.size(), s.k, "one attitude per aerial robot");
  require_finite("initial state q", initial.q);
  require_finite("initial state qdot", initial.qdot);
  require_finite("initial state theta_ar", initial.theta_ar);
  if (!std::isfinite(initial.t)) throw InputError("initial state t = " + format_number(initial.t) + ": expected a finite time");

  const SimulationOptions& opt = s.opt;
  SimulationResult res;
  res.saturation.torque_ticks.assign(s.n, 0);
  res.saturation.thrust_ticks.assign(s.k, 0);
  res.saturation.torque_time.assign(s.n, 0.0);
  res.saturation.thrust_time.assign(s.k, 0.0);
  res.pulse_time.assign(opt.pulses.size(), 0.0);

  s.x.segment(0, s.nq) = initial.q;
  s.x.segment(s.nq, s.nq) = initial.qdot;
  s.x.segment(2 * s.nq, s.k) = initial.theta_ar;
  s.x(s.nx - 2) = 0.0;
  s.x(s.nx - 1) = 0.0;
  s.cmd = Command::zero(s.model);
  s.dp.reset();
  s.evaluations = 0;
  s.tick_terms = nullptr;  // a previous run's controller is not this one

  // RK4 against the highest frequency (simulator.hpp, "RK4 and stiff loads").
  double h = opt.dt;
  if (opt.integrator == IntegratorKind::kSemiImplicit) {
    res.omega_max = highest_frequency(s.model, initial.q);
    res.step = h;
  } else if (opt.integrator == IntegratorKind::kRk4) {
    res.omega_max = highest_frequency(s.model, initial.q);
    const double needed = res.omega_max > 0.0 ? opt.max_step_omega / res.omega_max : opt.dt;
    if (opt.dt > needed) {
      if (opt.stiff_step == StiffStepPolicy::kRefuse)
        throw InputError("SimulationOptions.dt = " + format_number(opt.dt) + " s is too long for RK4 on this system: its highest "
                         "frequency is omega_max = " + format_number(res.omega_max) + " rad/s (" +
                         format_number(res.omega_max / (2.0 * std::numbers::pi)) + " Hz), which needs dt <= " + format_number(needed) +
                         " s (dt * omega_max <= " + format_number(opt.max_step_omega) + "; RK4 is unstable above 2.83)");
      res.substeps = static_cast<int>(std::min(std::ceil(opt.dt / needed), 1e9));
      h = opt.dt / res.substeps;
      res.note = "RK4 substepped: dt = " + format_number(opt.dt) + " s is too long for the highest frequency omega_max = " +
                 format_number(res.omega_max) + " rad/s (" + format_number(res.omega_max / (2.0 * std::numbers::pi)) +
                 " Hz); integrating with steps of " + format_number(h) + " s (" + std::to_string(res.substeps) +
                 " per dt, dt * omega_max <= " + format_number(opt.max_step_omega) + ")";
    }
    res.step = h;
  }

  std::optional<AtomicFile> log;
  std::streampos summary_pos = -1;
  if (!opt.log_path.empty()) {
    log.emplace(opt.log_path);
    log->stream().precision(12);
    auto& os = log->stream();
    os << "# magmas simulation log; columns: see magmas/sim/simulator.hpp\n# integrator: "
       << (opt.integrator == IntegratorKind::kRk4
               ? "rk4, step " + format_number(h) + " s (dt " + format_number(opt.dt) + " s, " + std::to_string(res.substeps) +
                     " steps per dt), omega_max " + format_number(res.omega_max) + " rad/s"
               : opt.integrator == IntegratorKind::kSemiImplicit
                   ? "semi-implicit (trapezoidal modal stiffness, explicit midpoint), step " + format_number(h) +
                         " s, omega_max " + format_number(res.omega_max) + " rad/s"
                   : std::string("adaptive Dormand-Prince 5(4)"))
       << "\n";
    summary_pos = os.tellp();
    os << std::string(kSummaryWidth, ' ') << "\n";  // the run's summary, written when it ends
    s.write_header(os);
  }

  const double t0 = initial.t, t_end = initial.t + opt.duration;
  auto tick_time = [&](long j) { return t0 + static_cast<double>(j) / opt.control_rate; };
  auto log_time = [&](long l) { return t0 + static_cast<double>(l) / opt.log_rate; };
  long j_tick = 0, l_log = 0;
  double t = t0, next_progress = t0 + opt.progress_interval;
  res.initial_energy = s.energies_at_x();
  auto track_scale = [&](const Energies& e) {
    res.energy_scale = std::max(res.energy_scale, e.kinetic + std::abs(e.elastic) +
                                                      std::abs(e.gravity - res.initial_energy.gravity) +
                                                      std::abs(s.x(s.nx - 2)) + std::abs(s.x(s.nx - 1)));
  };
  bool failed = false;

  auto fail = [&](SimulationStatus st, std::string msg) {
    res.status = st;
    res.message = std::move(msg);
    failed = true;
  };

  while (!failed) {
    const bool at_end = t >= t_end;
    // A tick at the final time would command nothing that is ever applied.
    if (!at_end && tick_time(j_tick) <= t) {
      s.tick(t, controller, res.saturation, observer);
      ++res.controller_ticks;
      ++j_tick;
    }
    if (log_time(l_log) <= t || at_end) {
      Energies e;
      if (log) {
        e = s.write_row(log->stream(), t);
        ++res.log_rows;
      } else {
        e = s.energies_at_x();
      }
      while (log_time(l_log) <= t) ++l_log;
      track_scale(e);
      if (!(std::abs(e.total()) <= opt.max_abs_energy)) {
        fail(SimulationStatus::kBlowUp, "blow-up at t = " + format_number(t) + " s: total energy " + format_number(e.total()) +
                                            " J exceeds max_abs_energy = " + format_number(opt.max_abs_energy) + " J");
        break;
      }
    }
    if (at_end) break;
    // Next break point.
    double te = std::min({tick_time(j_tick), log_time(l_log), t_end});
    for (const auto& p : opt.pulses) {
      for (double edge : {p.start, p.start + p.duration})
        if (edge > t && edge < te) te = edge;
    }
    const double tm = 0.5 * (t + te);
    s.any_pulse_active = false;
    for (std::size_t p = 0; p < opt.pulses.size(); ++p) {
      const auto& pu = opt.pulses[p];
      s.pulse_active[p] = (tm >= pu.start && tm < pu.start + pu.duration) ? 1 : 0;
      if (s.pulse_active[p]) {
        s.any_pulse_active = true;
        res.pulse_time[p] += te - t;
      }
    }
    for (int j = 0; j < s.n; ++j)
      if (s.tau_sat[j]) res.saturation.torque_time[j] += te - t;
    for (int r = 0; r < s.k; ++r)
      if (s.thrust_sat[r]) res.saturation.thrust_time[r] += te - t;

    s.x_prev = s.x;
    auto f = [&s](double tt, const Eigen::VectorXd& xs, Eigen::VectorXd& xd) { s.rhs(tt, xs, xd); };
    try {
      if (opt.integrator == IntegratorKind::kSemiImplicit) {
        res.steps += s.semi_implicit_integrate(t, te, h);
        res.max_step_taken = std::max(res.max_step_taken, std::min(h, te - t));
      } else if (opt.integrator == IntegratorKind::kRk4) {
        res.steps += s.rk4.integrate(f, t, te, s.x, h);
        res.max_step_taken = std::max(res.max_step_taken, std::min(h, te - t));
      } else {
        const AdaptiveResult ar = s.dp.integrate(f, t, te, s.x);
        res.steps += ar.accepted;
        res.rejected_steps += ar.rejected;
        if (!ar.ok()) {
          const double t_fail = ar.t;
          const auto bad = s.check_state(opt.max_abs_state, true);
          s.x = s.x_prev;
          fail(ar.status == IntegrationStatus::kNonFinite ? SimulationStatus::kNonFinite
                                                          : SimulationStatus::kIntegratorFailure,
               std::string("adaptive integrator stopped at t = ") + format_number(t_fail) + " s (" + to_string(ar.status) +
                   ")" + (bad ? ": " + *bad : "") + "; state kept at t = " + format_number(t) + " s");
          break;
        }
      }
    } catch (const NumericalError& e) {
      // The dynamics refuse a non-finite argument: the state diverged inside the step.
      s.x = s.x_prev;
      fail(SimulationStatus::kNonFinite, "non-finite state in the step from t = " + format_number(t) + " s to " + format_number(te) +
                                             " s: " + e.what());
      break;
    }
    if (const auto bad = s.check_state(opt.max_abs_state, false)) {
      const bool nonfinite = !s.x.allFinite();
      s.x = s.x_prev;
      fail(nonfinite ? SimulationStatus::kNonFinite : SimulationStatus::kBlowUp,
           (nonfinite ? "non-finite state at t = " : "blow-up at t = ") + format_number(te) + " s: " + *bad +
               (nonfinite ? "" : " exceeds max_abs_state = " + format_number(opt.max_abs_state)) + "; state kept at t = " +
               format_number(t) + " s");
      break;
    }
    t = te;
    if (opt.progress && t >= next_progress) {
      opt.progress(t);
      while (next_progress <= t) next_progress += opt.progress_interval;
    }
  }

  res.evaluations = s.evaluations;
  s.fill_view(t);
  res.final_state = s.view;
  res.final_energy = s.energies_at_x();
  res.work_in = s.x(s.nx - 2);
  res.work_damping = s.x(s.nx - 1);
  track_scale(res.final_energy);
  res.energy_residual = res.final_energy.total() - res.initial_energy.total() - (res.work_in - res.work_damping);
  if (res.ok() && std::abs(res.energy_residual) > 1e-9 &&
      std::abs(res.energy_residual) > opt.energy_tolerance * res.energy_scale) {
    res.status = SimulationStatus::kInaccurate;
    res.message = "energy-balance residual " + format_number(res.energy_residual) + " J is " +
                  format_number(res.relative_energy_residual()) + " of the energy scale " + format_number(res.energy_scale) +
                  " J (tolerance " + format_number(opt.energy_tolerance) + "): the trajectory may be inaccurate; " +
                  (opt.integrator != IntegratorKind::kAdaptive
                       ? "try a shorter dt (now " + format_number(h) + " s) or the adaptive integrator"
                       : std::string("try a tighter tolerance"));
  }
  if (log) {
    auto& os = log->stream();
    std::string line = "# status: " + std::string(to_string(res.status)) + "; energy_residual_J: " +
                       format_number(res.energy_residual) + "; energy_scale_J: " + format_number(res.energy_scale) +
                       "; relative_energy_residual: " + format_number(res.relative_energy_residual()) +
                       "; t_final: " + format_number(t);
    line.resize(kSummaryWidth, ' ');
    const std::streampos end = os.tellp();
    os.seekp(summary_pos);
    os << line;
    os.seekp(end);
    log->commit();
  }
  res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace magmas::sim

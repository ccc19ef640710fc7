// The real-time iteration MPC (magmas/ocp/rti_mpc.hpp).
#include "magmas/ocp/rti_mpc.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "magmas/core/format.hpp"
#include "magmas/ocp/collocation_interpolation.hpp"
#include "magmas_point_functor.hpp"

namespace magmas::ocp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

ValidationError check(bool ok, const std::string& name, double value, const std::string& expected) {
  if (!ok) return "rti: " + name + " = " + format_number(value) + ", expected " + expected;
  return std::nullopt;
}

}  // namespace

ValidationError RtiSettings::validate() const {
  if (auto e = validate_receding_horizon("rti", rate, control_rate, horizon, intervals, delay_ticks)) return e;
  if (auto e = check(initial_iterations >= 1, "initial_iterations", initial_iterations, ">= 1")) return e;
  if (auto e = check(std::isfinite(initial_tolerance) && initial_tolerance > 0.0, "initial_tolerance",
                     initial_tolerance, "> 0"))
    return e;
  if (auto e = check(qp_max_iterations >= 0, "qp_max_iterations", qp_max_iterations, ">= 0 (0: the default)"))
    return e;
  if (auto e = check(!std::isnan(tip_deflection_max) && tip_deflection_max > 0.0, "tip_deflection_max",
                     tip_deflection_max, "> 0 m (+inf: off)"))
    return e;
  if (auto e = check(!std::isnan(rate_limit) && rate_limit > 0.0, "rate_limit", rate_limit,
                     "> 0 N/s (+inf: off)"))
    return e;
  if (std::isfinite(tip_deflection_max)) {
    if (auto e = check(std::isfinite(soft_linear_weight) && soft_linear_weight >= 0.0, "soft_linear_weight",
                       soft_linear_weight, ">= 0"))
      return e;
    if (auto e = check(std::isfinite(soft_quadratic_weight) && soft_quadratic_weight > 0.0, "soft_quadratic_weight",
                       soft_quadratic_weight, "> 0 (keeps the QP strictly convex)"))
      return e;
  }
  return weights.validate("rti");
}

/// f(z) and df/dz (nx x nz) at one point by forward AD with derivative vectors of a
/// fixed capacity (no allocation; constants carry full-size zero derivatives).
struct RtiMpc::Linearisation {
  virtual ~Linearisation() = default;
  virtual void eval(const Eigen::VectorXd& z, Eigen::Ref<Eigen::VectorXd> f, Eigen::Ref<Eigen::MatrixXd> J) = 0;
};

namespace {

template <int Capacity>
struct FixedLinearisation final : RtiMpc::Linearisation {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, Capacity, 1>>;
  const MagmasModel& mo;
  detail::MagmasWork<AD> wk;
  Eigen::Matrix<AD, Eigen::Dynamic, 1> z, F;
  explicit FixedLinearisation(const MagmasModel& m)
      : mo(m), wk(m), z(2 * m.nq() + m.n() + 2 * m.k()), F(2 * m.nq()) {}
  void eval(const Eigen::VectorXd& zin, Eigen::Ref<Eigen::VectorXd> f, Eigen::Ref<Eigen::MatrixXd> J) override {
    const Eigen::Index nz = z.size(), nx = F.size();
    for (Eigen::Index i = 0; i < nz; ++i) {
      z(i).value() = zin(i);
      z(i).derivatives().setZero();
      z(i).derivatives()(i) = 1.0;
    }
    detail::thrust_force_dynamics(mo, wk, z, F);
    for (Eigen::Index r = 0; r < nx; ++r) {
      f(r) = F(r).value();
      J.row(r) = F(r).derivatives().head(nz).transpose();
    }
  }
};

std::unique_ptr<RtiMpc::Linearisation> make_linearisation(const MagmasModel& m) {
  const int nz = 2 * m.nq() + m.n() + 2 * m.k();
  if (nz <= 16) return std::make_unique<FixedLinearisation<16>>(m);
  if (nz <= 32) return std::make_unique<FixedLinearisation<32>>(m);
  if (nz <= 64) return std::make_unique<FixedLinearisation<64>>(m);
  throw InputError("rti: the system has " + std::to_string(nz) +
                   " state and control variables per point (2 (n + m) + n + 2 k), expected at most 64");
}

const RtiSettings& validated(const RtiSettings& s) {
  require_valid(s.validate());
  return s;
}

}  // namespace

RtiMpc::RtiMpc(const MagmasModel& model, const control::ControlGains& gains, Reference reference,
               const RtiSettings& s)
    : model_(model), settings_(validated(s)),
      track_(model, gains, std::move(reference), s.weights, Transcription::kTrapezoidal, s.intervals, s.horizon,
             s.elbow, "rti") {
  lin_ = make_linearisation(model);
  const int nx = 2 * model.nq(), nu = model.n() + 2 * model.k(), P = track_.problem().points();
  plan_.transcription = Transcription::kTrapezoidal;
  plan_.final_time = s.horizon;
  plan_.time = Eigen::VectorXd::LinSpaced(P, 0.0, s.horizon);
  plan_.states.setZero(nx, P);
  plan_.controls.setZero(nu, P);
  plan_.outputs.setZero(nx, P);
  plan_.success = true;
  fbar_.setZero(nx, P);
  xbar_shift_.resize(nx, P);
  ubar_shift_.resize(nu, P);
  E_.assign(static_cast<std::size_t>(P), Eigen::MatrixXd::Identity(nx, nx));
  F_.assign(static_cast<std::size_t>(P), Eigen::MatrixXd::Zero(nx, nu));
  const bool soft = std::isfinite(s.tip_deflection_max), rate = std::isfinite(s.rate_limit);
  const int n = model.n(), k = model.k();
  // Stage state: xi_p, plus with a rate limit the memory of the thrust forces (2 per robot):
  // stage 0, f_prev - fbar_0 (f_prev the last commanded force); stage p >= 1, df_{p-1}.
  auto nxs = [&](int) { return nx + (rate ? 2 * k : 0); };
  qp_.stages.resize(static_cast<std::size_t>(P));
  for (int p = 0; p < P; ++p) {
    OcpQpStage& st = qp_.stages[static_cast<std::size_t>(p)];
    const int nus = nu + (soft && p > 0 ? 1 : 0), ng = k + (soft && p > 0 ? 2 : 0) + (rate ? k : 0);
    if (p + 1 < P) {
      st.A.setZero(nxs(p + 1), nxs(p));
      st.B.setZero(nxs(p + 1), nus);
      if (rate) st.B.block(nx, n, 2 * k, 2 * k).setIdentity();  // the next stage's memory: df_p
      st.b.setZero(nxs(p + 1));
    }
    st.Q.setZero(nxs(p), nxs(p));
    st.S.setZero(nus, nxs(p));
    st.R.setZero(nus, nus);
    st.q.setZero(nxs(p));
    st.r.setZero(nus);
    st.lbx = Eigen::VectorXd::Constant(nxs(p), -kInf);
    st.ubx = Eigen::VectorXd::Constant(nxs(p), kInf);
    st.lbu = Eigen::VectorXd::Constant(nus, -kInf);
    st.ubu = Eigen::VectorXd::Constant(nus, kInf);
    if (nus > nu) st.lbu(nu) = 0.0;  // the slack s_p >= 0
    st.C.setZero(ng, nxs(p));
    st.D.setZero(ng, nus);
    st.lg = Eigen::VectorXd::Constant(ng, -kInf);
    st.ug = Eigen::VectorXd::Constant(ng, kInf);
  }
  qp_.x0.setZero(nxs(0));
  work_.z.resize(nx + nu);
  work_.I.setIdentity(nx, nx);
  work_.Np.resize(nx, nx);
  work_.WE.resize(nx, nx);
  work_.WF.resize(nx, nu);
  work_.qx.resize(nx);
  work_.e.resize(nx);
  work_.qdiag.resize(nx);
  last_force_.setZero(2 * k);
  u_cmd_.setZero(nu);
}

RtiMpc::~RtiMpc() = default;

void RtiMpc::reference_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const {
  track_.reference_at(t, x, u);
}

void RtiMpc::linearise() {
  const int nx = 2 * model_.nq(), nu = model_.n() + 2 * model_.k(), P = track_.problem().points();
  Eigen::VectorXd& z = work_.z;
  if (jac_.size() != static_cast<std::size_t>(P)) jac_.assign(static_cast<std::size_t>(P), Eigen::MatrixXd(nx, nx + nu));
  for (int p = 0; p < P; ++p) {
    z.head(nx) = plan_.states.col(p);
    z.tail(nu) = plan_.controls.col(p);
    lin_->eval(z, fbar_.col(p), jac_[static_cast<std::size_t>(p)]);
  }
  if (!fbar_.allFinite())
    throw NumericalError("rti: the dynamics are not finite along the predicted trajectory at t = " +
                         format_number(origin_) + " s");
}

void RtiMpc::build_qp() {
  const CollocationProblem& pb = track_.problem();
  const TrackingCost& tc = pb.tracking;
  const int n = model_.n(), m = model_.m(), k = model_.k(), nx = 2 * model_.nq(), nu = n + 2 * k;
  const int N = pb.intervals, P = N + 1;
  const double h = pb.final_time / N;
  const bool soft = std::isfinite(settings_.tip_deflection_max);
  const Eigen::VectorXd& fmin = track_.thrust_min();
  const Eigen::VectorXd& fmax = track_.thrust_max();
  // Scratch of the constructor's sizes (no allocation per tick).
  const Eigen::MatrixXd& I = work_.I;
  Eigen::MatrixXd &Np = work_.Np, &WE = work_.WE, &WF = work_.WF;
  Eigen::VectorXd &qx = work_.qx, &e = work_.e, &qdiag = work_.qdiag;
  Eigen::PartialPivLU<Eigen::MatrixXd>& lu = work_.lu;
  max_defect_ = 0.0;
  for (int p = 0; p < P; ++p) {
    OcpQpStage& st = qp_.stages[static_cast<std::size_t>(p)];
    const Eigen::MatrixXd& J = jac_[static_cast<std::size_t>(p)];
    Eigen::MatrixXd& E = E_[static_cast<std::size_t>(p)];
    Eigen::MatrixXd& F = F_[static_cast<std::size_t>(p)];
    if (p > 0) {
      // E_p = (I - h/2 A_p)^-1, F_p = E_p h/2 B_p.
      Np = I - 0.5 * h * J.leftCols(nx);
      lu.compute(Np);
      const double rcond = lu.rcond();
      if (!(rcond > 1e-12))
        throw NumericalError("rti: I - h/2 df/dx is singular at point " + std::to_string(p) + " (rcond " +
                             format_number(rcond) + "): an open-loop rate above 2/h = " + format_number(2.0 / h) +
                             " 1/s; use more intervals");
      E = lu.inverse();
      F = (0.5 * h) * E.lazyProduct(J.rightCols(nu));
    }
    // Cost: w_p (x - xr)^T Wx (x - xr) + w_p (u - ur)^T Wu (u - ur), + the terminal term.
    const double w = h * ((p == 0 || p == N) ? 0.5 : 1.0);
    // Qx is diagonal: scale rows instead of multiplying (the products are small, lazyProduct
    // avoids the blocked GEMM's set-up, measured 2x on 10 x 10 blocks).
    qdiag = 2.0 * w * tc.state_weight;
    if (p == N) qdiag += 2.0 * tc.terminal_weight;
    e = plan_.states.col(p) - tc.state_reference.col(p);
    qx = qdiag.cwiseProduct(e);
    WE = qdiag.asDiagonal() * E;
    WF = qdiag.asDiagonal() * F;
    st.Q.topLeftCorner(nx, nx) = E.transpose().lazyProduct(WE);
    auto Su = st.S.topLeftCorner(nu, nx);
    Su = F.transpose().lazyProduct(WE);
    auto Ruu = st.R.topLeftCorner(nu, nu);
    Ruu = F.transpose().lazyProduct(WF);
    Ruu.diagonal() += 2.0 * w * tc.control_weight;
    st.q.head(nx).noalias() = E.transpose() * qx;
    auto ru = st.r.head(nu);
    ru.noalias() = F.transpose() * qx;
    ru += (2.0 * w * tc.control_weight.array() *
           (plan_.controls.col(p) - tc.control_reference.col(p)).array()).matrix();
    // Dynamics to the next stage.
    if (p < N) {
      Np = I + 0.5 * h * J.leftCols(nx);
      st.A.topLeftCorner(nx, nx) = Np.lazyProduct(E);
      auto Bu = st.B.topLeftCorner(nx, nu);
      Bu = Np.lazyProduct(F);
      Bu += 0.5 * h * J.rightCols(nu);
      st.b.head(nx) = -(plan_.states.col(p + 1) - plan_.states.col(p) - 0.5 * h * (fbar_.col(p) + fbar_.col(p + 1)));
      max_defect_ = std::max(max_defect_, st.b.head(nx).cwiseAbs().maxCoeff());
    }
    // Torque limits: bounds on du.
    if (track_.torque_limited()) {
      st.lbu.head(n) = -track_.torque_limit() - plan_.controls.col(p).head(n);
      st.ubu.head(n) = track_.torque_limit() - plan_.controls.col(p).head(n);
    }
    // Thrust norms: |fbar_j|^2 + 2 fbar_j^T df_j in [fmin_j^2, fmax_j^2]. The curvature of an
    // active upper bound, -y 2 I with the multiplier y <= 0 of the last QP, is convex and added
    // to R: without it the linearised annulus leaves the thrust's direction free, and full
    // steps along it cycle (measured: no convergence within 30 iterations after a kick).
    // The lower bound's curvature is concave and left out (the QP must stay convex).
    const bool have_y = sol_.y_g.size() == static_cast<std::size_t>(P);
    for (int j = 0; j < k; ++j) {
      if (have_y) {
        const double y = sol_.y_g[static_cast<std::size_t>(p)](j);
        if (y < 0.0) st.R.block(n + 2 * j, n + 2 * j, 2, 2).diagonal().array() += -2.0 * y;
      }
      const Eigen::Vector2d fb = plan_.controls.col(p).segment<2>(n + 2 * j);
      st.D.row(j).setZero();
      st.D.block(j, n + 2 * j, 1, 2) = 2.0 * fb.transpose();
      st.lg(j) = fmin(j) > 0.0 ? fmin(j) * fmin(j) - fb.squaredNorm() : -kInf;
      st.ug(j) = fmax(j) * fmax(j) - fb.squaredNorm();
    }
    // Soft tip bound: |c^T (xbar + dx)| <= w_max + s_p, c = Phi(L) on delta.
    if (soft && p > 0) {
      Eigen::RowVectorXd c = Eigen::RowVectorXd::Zero(nx);
      c.segment(n, m) = model_.phi_tip().transpose();
      const double wbar = c.dot(plan_.states.col(p)), wmax = settings_.tip_deflection_max;
      for (int side = 0; side < 2; ++side) {
        const int row = k + side;
        st.C.row(row).head(nx) = c * E;
        st.D.row(row).head(nu) = c * F;
        st.D(row, nu) = side == 0 ? -1.0 : 1.0;
        if (side == 0) st.ug(row) = wmax - wbar;   // c^T dx - s <= w_max - wbar
        else st.lg(row) = -wmax - wbar;            // c^T dx + s >= -w_max - wbar
      }
      st.R(nu, nu) = 2.0 * w * settings_.soft_quadratic_weight;
      st.r(nu) = w * settings_.soft_linear_weight;
    }
    // Rate limit on each thrust magnitude, linearised along the thrust directions
    // nhat = fbar / |fbar|: |f_p| - |f_{p-1}| within r h between points, and at p = 0 |f_0|
    // within r / control_rate of the last commanded |f_prev| (the x0 entries e = f_prev - fbar_0,
    // |f_prev| ~ |fbar_0| + nhat_0^T e). The actuator limits the magnitude, not the direction,
    // so the direction stays free; the price is the linearisation's error in the tangential
    // direction, measured in closed loop after a pulse: 0.5 s of 2 s with the command
    // clipped by more than a tenth of a step (against 1.7 s without the rows), while a
    // strict per-component box, feasible to 0.02 s, damped the pulse 5x worse (24 vs 4.9 mm).
    if (std::isfinite(settings_.rate_limit)) {
      const int r0 = k + (soft && p > 0 ? 2 : 0);
      const double r = settings_.rate_limit;
      for (int j = 0; j < k; ++j) {
        const int row = r0 + j;
        st.C.row(row).setZero();
        st.D.row(row).setZero();
        st.lg(row) = -kInf;
        st.ug(row) = kInf;
        const Eigen::Vector2d fb = plan_.controls.col(p).segment<2>(n + 2 * j);
        const Eigen::Vector2d fa = plan_.controls.col(p > 0 ? p - 1 : 0).segment<2>(n + 2 * j);
        const double nb = fb.norm(), na = fa.norm();
        if (!(nb > 0.0 && na > 0.0) || (p == 0 && !have_last_force_)) continue;
        st.D.block(row, n + 2 * j, 1, 2) = (fb / nb).transpose();
        st.C.block(row, nx + 2 * j, 1, 2) = -(fa / na).transpose();
        const double step = p == 0 ? r / settings_.control_rate : r * h;
        const double jump = p == 0 ? 0.0 : nb - na;
        st.lg(row) = -step - jump;
        st.ug(row) = step - jump;
      }
    }
  }
}

void RtiMpc::prepare(double t) {
  const auto t0 = std::chrono::steady_clock::now();
  const CollocationProblem& pb = track_.problem();
  const int P = pb.points();
  const double h = pb.final_time / (P - 1);
  if (t != origin_) {  // shift the iterate to the new tick (the last point held)
    const double shift = t - origin_;
    for (int p = 0; p < P; ++p) {
      interpolate_state(plan_, shift + p * h, xbar_shift_.col(p));
      interpolate_control(plan_, shift + p * h, ubar_shift_.col(p));
    }
    plan_.states = xbar_shift_;
    plan_.controls = ubar_shift_;
    origin_ = t;
  }
  track_.set_references(t);
  const auto t1 = std::chrono::steady_clock::now();
  linearise();
  const auto t2 = std::chrono::steady_clock::now();
  build_qp();
  const auto t3 = std::chrono::steady_clock::now();
  condensed_.prepare(qp_, &guess_);
  prepared_ = true;
  prep_seconds_ = seconds_since(t0);
  const auto d = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  prep_times_ = {d(t0, t1), d(t1, t2), d(t2, t3), prep_seconds_ - d(t0, t3)};
}

bool RtiMpc::feedback(const sim::SimState& state) {
  if (!prepared_) throw NumericalError("rti: feedback without a preparation");
  const int nq = model_.nq();
  track_.set_initial_state(origin_, state.q, state.qdot);
  qp_.x0.head(nq) = state.q - plan_.states.col(0).head(nq);
  qp_.x0.segment(nq, nq) = state.qdot - plan_.states.col(0).tail(nq);
  if (std::isfinite(settings_.rate_limit))
    qp_.x0.tail(2 * model_.k()) = last_force_ - plan_.controls.col(0).tail(2 * model_.k());
  condensed_.feedback(qp_.x0, sol_, settings_.qp_max_iterations);
  prepared_ = false;
  if (!sol_.ok()) return false;
  apply_step();
  guess_ = condensed_.dense_result().active;
  return true;
}

void RtiMpc::apply_step() {
  const int nx = 2 * model_.nq(), nu = model_.n() + 2 * model_.k(), P = track_.problem().points();
  Eigen::VectorXd dx(nx);
  step_norm_ = 0.0;
  max_slack_ = 0.0;
  for (int p = 0; p < P; ++p) {
    const auto sp = static_cast<std::size_t>(p);
    const auto du = sol_.u[sp].head(nu);
    if (p == 0) dx = qp_.x0.head(nx);
    else dx.noalias() = E_[sp] * sol_.x[sp].head(nx) + F_[sp] * du;
    if (sol_.u[sp].size() > nu) max_slack_ = std::max(max_slack_, sol_.u[sp](nu));
    step_norm_ = std::max({step_norm_, p > 0 ? dx.cwiseAbs().maxCoeff() : 0.0, du.cwiseAbs().maxCoeff()});
    plan_.states.col(p) += dx;
    plan_.controls.col(p) += du;
    // f at the new point, to first order (for the interpolation between the points).
    const Eigen::MatrixXd& J = jac_[sp];
    plan_.outputs.col(p) = fbar_.col(p);
    plan_.outputs.col(p).noalias() += J.leftCols(nx) * dx;
    plan_.outputs.col(p).noalias() += J.rightCols(nu) * du;
  }
}

RtiIterateResult RtiMpc::iterate(double t, const sim::SimState& state, int max_iterations, double tolerance) {
  RtiIterateResult r;
  for (int it = 0; it < max_iterations; ++it) {
    prepare(t);
    if (!feedback(state)) {
      r.message = "rti: the QP of SQP iteration " + std::to_string(it + 1) + " failed: " + sol_.message;
      r.iterations = it + 1;
      r.max_defect = max_defect_;
      return r;
    }
    r.iterations = it + 1;
    r.step_norm = step_norm_;
    if (step_norm_ <= tolerance) {
      r.converged = true;
      break;
    }
  }
  // The defects at the returned point.
  linearise();
  build_qp();
  r.max_defect = max_defect_;
  r.message = r.converged ? "converged: |dz|_inf = " + format_number(r.step_norm) + " after " +
                                std::to_string(r.iterations) + " iterations"
                          : "not converged after " + std::to_string(r.iterations) + " iterations: |dz|_inf = " +
                                format_number(r.step_norm);
  return r;
}

RtiIterateResult RtiMpc::initialise(double t, const sim::SimState& state) {
  track_.set_tick(t, state.q, state.qdot);
  const CollocationProblem& pb = track_.problem();
  plan_.states = pb.tracking.state_reference;
  plan_.controls = pb.tracking.control_reference;
  plan_.states.col(0) = pb.x_initial;
  plan_.outputs.setZero();
  origin_ = t;
  guess_.clear();
  return iterate(t, state, settings_.initial_iterations, settings_.initial_tolerance);
}

void RtiMpc::activate() {
  applied_ = plan_;
  applied_origin_ = origin_;
  if (!apply_) {
    apply_ = std::make_unique<PlannedControls>(model_, applied_, settings_.control_rate, settings_.inner);
    apply_->set_recording(false);
  }
  apply_->set_time_origin(applied_origin_);
}

void RtiMpc::compute(double t, const sim::SimState& state, sim::Command& u) {
  const double period = 1.0 / settings_.rate;
  if (!started_) {
    started_ = true;
    first_tick_ = t;
    tick_count_ = 1;
    const auto t0 = std::chrono::steady_clock::now();
    const RtiIterateResult r = initialise(t, state);
    RtiTick tick;
    tick.time = t;
    tick.feedback_seconds = seconds_since(t0);
    tick.qp_iterations = r.iterations;
    tick.success = r.converged;
    tick.status = r.message;
    ticks_.push_back(tick);
    if (!sol_.ok()) throw NumericalError("rti: the first tick at t = " + format_number(t) + " s failed: " + r.message);
    activate();
    prepare(first_tick_ + period);
  } else if (t >= first_tick_ + static_cast<double>(tick_count_) * period - 1e-9) {
    ++tick_count_;
    if (pending_) {  // delay_ticks = 1: the previous tick's plan starts now
      activate();
      pending_ = false;
    }
    if (!prepared_ || std::abs(origin_ - t) > 1e-9) prepare(t);
    RtiTick tick;
    tick.time = t;
    tick.preparation_seconds = prep_seconds_;
    const auto t0 = std::chrono::steady_clock::now();
    tick.success = feedback(state);
    tick.feedback_seconds = seconds_since(t0);
    tick.qp_iterations = sol_.iterations;
    tick.status = sol_.message;
    tick.max_slack = max_slack_;
    if (tick.success) {
      if (settings_.delay_ticks == 0) activate();
      else pending_ = true;
    } else {
      ++failures_;
    }
    ticks_.push_back(tick);
    prepare(first_tick_ + static_cast<double>(tick_count_) * period);
  }
  apply_->compute(t, state, u);
  for (Eigen::Index j = 0; j < u.thrust.size(); ++j)
    u.thrust(j) = std::clamp(u.thrust(j), track_.thrust_min()(j), track_.thrust_max()(j));
  // The force just commanded (the applied plan at the hold's midpoint, as PlannedControls
  // reads it), the rate limit's f_prev at the next tick.
  if (std::isfinite(settings_.rate_limit)) {
    // Its magnitude is the clamped thrust u.thrust: a force beyond the bounds would make
    // the next QP's first rate row contradict its thrust-bound row.
    interpolate_control(applied_, t - applied_origin_ + 0.5 / settings_.control_rate, u_cmd_);
    for (int j = 0; j < model_.k(); ++j) {
      auto f = u_cmd_.segment<2>(model_.n() + 2 * j);
      const double nf = f.norm();
      last_force_.segment<2>(2 * j) = nf > 0.0 ? Eigen::Vector2d(f * (u.thrust(j) / nf)) : Eigen::Vector2d(f);
    }
    have_last_force_ = true;
  }
}

double RtiMpc::real_time_factor() const {
  std::vector<double> s;
  for (std::size_t i = 1; i < ticks_.size(); ++i) s.push_back(ticks_[i].preparation_seconds + ticks_[i].feedback_seconds);
  if (s.empty()) return 0.0;
  std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
  return s[s.size() / 2] * settings_.rate;
}

}  // namespace magmas::ocp

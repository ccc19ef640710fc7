#include "magmas/ocp/mpc_tracking_problem.hpp"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <sstream>

#include "magmas/core/format.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "magmas/ocp/magmas_point_function.hpp"
#include "magmas/ocp/static_equilibrium.hpp"

namespace magmas::ocp {

ValidationError validate_receding_horizon(const std::string& who, double rate, double control_rate, double horizon,
                                         int intervals, int delay_ticks) {
  auto fail = [&](const std::string& name, double value, const std::string& expected) -> ValidationError {
    return who + ": " + name + " = " + format_number(value) + ", expected " + expected;
  };
  if (!(std::isfinite(rate) && rate > 0.0)) return fail("rate", rate, "> 0 Hz");
  if (!(std::isfinite(control_rate) && control_rate >= rate))
    return fail("control_rate", control_rate, ">= rate = " + format_number(rate) + " Hz");
  if (!(std::isfinite(horizon) && horizon > 0.0)) return fail("horizon", horizon, "> 0 s");
  if (!(intervals >= 2 && intervals <= 500)) return fail("intervals", intervals, "2..500");
  if (!(delay_ticks == 0 || delay_ticks == 1)) return fail("delay_ticks", delay_ticks, "0 or 1");
  return std::nullopt;
}

ValidationError NmpcWeights::validate(const std::string& who) const {
  for (auto [name, v] : {std::pair<const char*, double>{"weights.joint_angle", joint_angle},
                         {"weights.joint_rate", joint_rate}, {"weights.torque", torque},
                         {"weights.terminal_factor", terminal_factor}, {"weights.vibration_scale", vibration_scale}})
    if (!(std::isfinite(v) && v >= 0.0)) return who + ": " + name + " = " + format_number(v) + ", expected >= 0";
  return std::nullopt;
}

MpcTrackingProblem::MpcTrackingProblem(const MagmasModel& model, const control::ControlGains& gains,
                                       Reference reference, const NmpcWeights& w, Transcription transcription,
                                       int intervals, double horizon, int elbow, std::string who)
    : model_(model), reference_(std::move(reference)), elbow_(elbow), who_(std::move(who)), ref_data_(model),
      ref_J_(3, model.n()) {
  require_valid(w.validate(who_));
  if (!reference_) throw InputError(who_ + ": no reference");
  const int n = model.n(), m = model.m(), k = model.k(), nq = model.nq(), nx = 2 * nq, nu = n + 2 * k;
  if (n < 3 || m < 1 || k < 1)
    throw InputError(who_ + ": needs an arm of n >= 3 links (the reference is an end-effector pose, three degrees "
                     "of freedom), m >= 1 modes and k >= 1 aerial robots; the system has n = " + std::to_string(n) +
                     ", m = " + std::to_string(m) + ", k = " + std::to_string(k));
  thrust_min_ = model.thrust_min();
  thrust_max_ = model.thrust_max();
  torque_limited_ = model.has_torque_limit();
  torque_scale_ = Eigen::VectorXd::Constant(n, 200.0);
  if (torque_limited_) torque_scale_ = model.torque_limit();
  // The point function with no running cost of its own: the whole cost is the
  // tracking term (f_static only scales a term whose weight is zero).
  PlanWeights pw;
  pw.effort = pw.thrust_deviation = pw.vibration = pw.smoothness = 0.0;
  fn_ = make_magmas_point_function(model, pw, torque_scale_, thrust_max_, Eigen::VectorXd::Zero(2 * k));

  CollocationProblem& pb = problem_;
  pb.transcription = transcription;
  pb.intervals = intervals;
  pb.final_time = horizon;
  require_valid(static_cast<const CollocationGrid&>(pb).validate());
  pb.x_initial = Eigen::VectorXd::Zero(nx);
  if (torque_limited_) {
    pb.u_lower = Eigen::VectorXd::Constant(nu, -std::numeric_limits<double>::infinity());
    pb.u_upper = Eigen::VectorXd::Constant(nu, std::numeric_limits<double>::infinity());
    pb.u_lower.head(n) = -torque_scale_;
    pb.u_upper.head(n) = torque_scale_;
  }
  const MagmasOutputs out(model);
  const int P = pb.points();
  for (int p = 0; p < P; ++p)
    for (int j = 0; j < k; ++j)
      pb.point_constraints.push_back(
          {p, out.thrust_sq0 + j, thrust_min_(j) * thrust_min_(j), thrust_max_(j) * thrust_max_(j)});
  TrackingCost& tc = pb.tracking;
  tc.state_weight.resize(nx);
  tc.state_weight.segment(0, n).setConstant(w.joint_angle);
  tc.state_weight.segment(n, m) = w.vibration_scale * gains.lqr_q_deflection * model.stiffness_diag();  // q_d Kbar (19)
  tc.state_weight.segment(nq, n).setConstant(w.joint_rate);
  tc.state_weight.segment(nq + n, m).setConstant(w.vibration_scale * gains.lqr_q_velocity);
  tc.control_weight.resize(nu);
  tc.control_weight.head(n).setConstant(w.torque);
  tc.control_weight.tail(2 * k).setConstant(gains.lqr_r_thrust);
  tc.terminal_weight = w.terminal_factor * tc.state_weight;
  tc.state_reference.setZero(nx, P);  // filled at every tick; zero, not garbage, for validate()
  tc.control_reference.setZero(nu, P);
  require_valid(validate(pb, *fn_));
}

void MpcTrackingProblem::reference_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const {
  const int n = model_.n(), nq = model_.nq();
  const control::PoseReference ref = reference_(t);
  // n = 3: the closed-form IK and J^-1 xi_d'; n > 3: the DLS IK seeded by the last
  // reference solution (continuous along the reference) and the minimum-norm J^+ xi_d'.
  ref_theta_ = control::arm_inverse_kinematics(model_, ref.pose, elbow_, ref_theta_);
  const StaticEquilibrium eq = static_equilibrium(model_, ref_theta_);
  end_effector_jacobian(model_, ref_data_, ConstVectorRef<double>(eq.q), ref_J_);
  x.head(nq) = eq.q;
  x.tail(nq).setZero();
  if (n == 3)
    x.segment(nq, n) = ref_J_.partialPivLu().solve(ref.velocity);
  else
    x.segment(nq, n) = control::minimum_norm_joint_rates(ref_J_, ref.velocity);
  u = eq.u;
}

void MpcTrackingProblem::set_tick(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
  set_references(t);
  set_initial_state(t, q, qdot);
}

void MpcTrackingProblem::set_references(double t) {
  CollocationProblem& pb = problem_;
  const int P = pb.points();
  const double h = pb.final_time / (P - 1);
  for (int p = 0; p < P; ++p) {
    reference_at(t + p * h, pb.tracking.state_reference.col(p), pb.tracking.control_reference.col(p));
    if (!pb.tracking.state_reference.col(p).allFinite() || !pb.tracking.control_reference.col(p).allFinite()) {
      std::ostringstream os;
      os << who_ << ": the reference at t = " << format_number(t + p * h) << " s is not finite: x_ref = ["
         << pb.tracking.state_reference.col(p).transpose() << "], u_ref = ["
         << pb.tracking.control_reference.col(p).transpose() << "]";
      throw NumericalError(os.str());
    }
  }
}

void MpcTrackingProblem::set_initial_state(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
  CollocationProblem& pb = problem_;
  const int nq = model_.nq();
  if (!q.allFinite() || !qdot.allFinite())
    throw NumericalError(who_ + ": the measured state at t = " + format_number(t) + " s is not finite");
  pb.x_initial.head(nq) = q;
  pb.x_initial.tail(nq) = qdot;
}

}  // namespace magmas::ocp

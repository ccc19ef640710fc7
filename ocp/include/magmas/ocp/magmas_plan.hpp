#pragma once
/// \file magmas_plan.hpp
/// Optimal load-tip trajectories of the MAGMaS by direct collocation
/// (collocation.hpp) of the full flexible dynamics (paper eq. (10), lib's
/// templated algorithms in magmas/model/dynamics.hpp, differentiated by AD).
///
/// Decisions (documented here because the paper does not fix them):
///  - State x = (q, qdot), dim 2(n+m). Control u = (tau (n, N m), and per
///    aerial robot a 2-D thrust FORCE f_j = (fx, fy) in the world frame (N)),
///    dim n + 2k. A thrust force is smooth and its bound |f_j| <= thrust_max is
///    convex (a disc), unlike (lambda, attitude) with its angle wrap. The robot's
///    thrust and attitude follow: lambda_j = |f_j|, theta_ar_j = atan2(-fx, fy)
///    (thrust along the body y axis, magmas_model.hpp). A thrust_min > 0 is
///    enforced as |f_j|^2 >= thrust_min^2 (non-convex, optional).
///  - Generalised force of the thrust: J_f(x_j)^T f_j (kin::add_load_point_force_from_kinematics,
///    the column of B of eq. (11) for an arbitrary direction).
///  - Point-function outputs (point_function.hpp), index o (MagmasOutputs):
///      [0, nx)          f = (qdot, qddot)
///      nx               running cost l = w_e sum_i (tau_i / tau_max_i)^2
///                         + w_f sum_j |f_j - f_j^s|^2 / thrust_max_j^2
///                         + w_v 1/2 deltadot^T deltadot   (modal kinetic energy, J)
///                       f^s: the static feedforward thrust of the initial state (eq. 15)
///      nx+1, nx+2, nx+3 load-tip pose: x, y (m, world), angle theta_bar_l + atan(w'(L)) (rad)
///      nx+4 .. nx+3+k   |f_j|^2 (N^2)
///      nx+4+k           tip deflection w(L) (m, load frame)
///      nx+5+k           rigid load angle theta_bar_l = sum_i theta_i + theta_l (rad): the
///                       angle of the undeformed load, the meaning of initial.tip[2] and target.tip[2]
///      nx+6+k ..        heights y (m, world) of the points bounds.min_height checks
///                       (MagmasOutputs::height_points): the arm joints 1..n (elbow, wrist,
///                       end effector = clamp), the deflected load at x = L/4, L/2, 3L/4, L
///                       and at each robot's attachment point x_j
///  - Rest to rest with zero residual vibration: x_0 fixed at a static
///    equilibrium and u_0 fixed at its feedforward; at T, qdot = 0 and
///    qddot(x_N, u_N) = 0: with the final controls held, the system stays at rest
///    (the modal deflection sits at ITS static equilibrium under those controls,
///    modal velocities zero: no residual vibration).
///  - Static equilibrium of an arm pose theta (static_equilibrium.hpp), for any
///    k >= 0, m >= 0; for k >= 1, m >= 1 the paper's eq. (15), least-norm thrusts
///    perpendicular to the load that zero the tip deflection
///    (control::gravity_deflection_feedforward): delta = K^-1 (Phi_r lambda - g_delta),
///    tau = g_theta - (sum_j J_f(x_j)^T f_j)_theta. Each robot j's hold thrust is
///    checked against its own thrust_max(j); it is robot j's reference f_j^s of the cost.
///  - Tip angle: initial.tip[2] and target.tip[2] are both the RIGID load angle
///    theta_bar_l (the direction of the undeformed load, = end-effector angle + clamp
///    angle), never the tangent of the deflected tip (which on a soft load differs by
///    atan w'(L), tenths of a radian): the start pose and the target mean the same
///    thing, and the rigid inverse kinematics of both is exact. The tangent angle
///    stays an output (tip_angle, trajectory.csv). The target angle counts modulo
///    2 pi: the constraint takes the representative nearest the guess's final pose.
///  - Start pose (from initial.tip) and initial guess: the rigid-load damped-least-
///    squares IK of the load tip (control::rigid_inverse_kinematics, lever = L, inside
///    bounds.joint_angle, angles wrapped; plan_tip_inverse_kinematics) along a
///    minimum-jerk tip path (control::MinimumJerkTrajectory), each point seeded by the
///    previous one, with a posture term toward the start pose for redundant arms
///    (n > 3); for n = 3 seeded by the closed-form inverse_kinematics_3link of the
///    task's elbow branch (the paper's guess, unchanged). Joint rates: the least-squares
///    pseudo-inverse of the rigid tip Jacobian, rows (x, y, angle), or (x, y) for n < 3
///    (which cannot fix the tip angle: a target or initial angle is refused, the IK is
///    position only). The static equilibrium deflection and feedforward at each point.
///    An unreachable start pose is an InputError naming initial.tip and the IK's message.
///  - Sizes: n >= 1 joints, m = 0..10 modes, k = 0..4 aerial robots (the point
///    function's compiled sizes; others throw InputError naming the sizes, before any
///    other check).
///  - Outcome (PlanReport::outcome): "failure" when Ipopt did not converge (the
///    diagnosis then names the largest constraint violations of the returned point,
///    CollocationResult::largest_violations); "success_with_warnings" when it
///    converged but a PlanWarning questions the plan's accuracy or optimality
///    (plan_warnings); "success" otherwise. CollocationResult::success keeps its
///    meaning (the solver converged).
/// SI units, radians.
#include <string>
#include <vector>

#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/magmas_point_function.hpp"
#include "magmas/ocp/plan_kinematics.hpp"
#include "magmas/ocp/plan_replay.hpp"
#include "magmas/ocp/plan_task.hpp"
#include "magmas/ocp/plan_transcription.hpp"
#include "magmas/ocp/plan_warnings.hpp"
#include "magmas/ocp/static_equilibrium.hpp"

namespace magmas::ocp {

struct PlanReport {
  CollocationResult solution;        ///< status, iterations, objective, violation, solve time, trajectory
  /// Through the simulator (only if the solve succeeded): with the stabilising
  /// ReplayFeedback (`replay`, the plan's check) and purely open loop (`open_loop`).
  SimulatorReplay replay, open_loop;
  bool replayed = false;
  double max_tip_deflection = 0.0;   ///< m, over the plan's points
  double peak_thrust = 0.0;          ///< N, max_j,p |f_j|
  Eigen::VectorXd peak_thrust_per_robot;  ///< N, dim k: max_p |f_j| of each robot j
  double peak_torque = 0.0;          ///< N m, max_i,p |tau_i|
  /// A human diagnosis when the solve failed, naming the largest constraint
  /// violations of the returned point; empty on success.
  std::string diagnosis;
  std::vector<PlanWarning> warnings;  ///< plan_warnings, only after a converged solve
  /// "success", "success_with_warnings" or "failure" (see the file comment).
  std::string outcome = "failure";
};
/// transcribe + solve + replay. `warm` (optional): a previous solution of the
/// same task size, used as a warm start (primal and multipliers).
PlanReport plan(const MagmasModel& model, const PlanTask& task, const CollocationResult* warm = nullptr,
                double replay_control_rate = 2000.0);

}  // namespace magmas::ocp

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
///  - Static equilibrium of an arm pose theta (paper eq. (15), least-norm thrusts
///    perpendicular to the load that zero the tip deflection,
///    control::gravity_deflection_feedforward): delta = K^-1 (Phi_r lambda - g_delta),
///    tau = g_theta - (sum_j J_f(x_j)^T f_j)_theta.
///  - Tip angle: initial.tip[2] and target.tip[2] are both the RIGID load angle
///    theta_bar_l (the direction of the undeformed load, = end-effector angle + clamp
///    angle), never the tangent of the deflected tip (which on a soft load differs by
///    atan w'(L), tenths of a radian): the start pose and the target mean the same
///    thing, and the rigid inverse kinematics of both is exact. The tangent angle
///    stays an output (tip_angle, trajectory.csv). The target angle counts modulo
///    2 pi: the constraint takes the representative nearest the guess's final pose.
///  - Initial guess: rigid-load inverse kinematics (control::end_effector_from_rigid_tip,
///    control::inverse_kinematics_3link) of a minimum-jerk tip path
///    (control::MinimumJerkTrajectory), joint rates J_xi^-1 xi_dot, and the static
///    equilibrium deflection and feedforward at each point. Joint angles (the
///    initial pose too) are unwrapped along the path and shifted by multiples of
///    2 pi into bounds.joint_angle where a representative exists (the dynamics
///    depend on them only through sin and cos).
///  - AD kernels are compiled for the paper's sizes: n = 3, k = 1, m in {1, 2}
///    (other sizes throw InputError naming the sizes, before any other check).
///  - Outcome (PlanReport::outcome): "failure" when Ipopt did not converge (the
///    diagnosis then names the largest constraint violations of the returned point,
///    CollocationResult::largest_violations); "success_with_warnings" when it
///    converged but a PlanWarning questions the plan's accuracy or optimality
///    (plan_warnings); "success" otherwise. CollocationResult::success keeps its
///    meaning (the solver converged).
/// SI units, radians.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magmas/model/system_config.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::ocp {

struct PlanWeights {
  double effort = 1.0;            ///< w_e on (tau / tau_max)^2 (1/s of cost)
  double thrust_deviation = 1.0;  ///< w_f on |f - f^s|^2 / thrust_max^2
  double vibration = 10.0;        ///< w_v on the modal kinetic energy (1/(J s))
  double smoothness = 1e-3;       ///< s on (du / u_max)^2 / dt0 for every control
};

struct TipWaypoint {
  double time = 0.0;                                  ///< s, in (0, T)
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< m, world
};

/// A planning task (experiments/tasks/*.yaml; schema and reader: magmas/io/task_file.hpp).
struct PlanTask {
  Transcription transcription = Transcription::kHermiteSimpson;
  int intervals = 50;
  double final_time = 3.0;  ///< s (fixed T, or the guess of a free T)
  bool free_final_time = false;
  double final_time_min = 0.0, final_time_max = 0.0, time_weight = 0.0;
  Eigen::Vector3d initial_tip = Eigen::Vector3d::Zero();  ///< x, y (m), angle (rad): rigid IK gives theta_0
  std::optional<Eigen::VectorXd> initial_joint_angles;    ///< overrides initial_tip if given (dim n)
  Eigen::Vector2d target_tip = Eigen::Vector2d::Zero();   ///< final tip position, m
  std::optional<double> target_tip_angle;                 ///< final tip angle, rad (free if absent)
  /// Final tip deflection w(L), m (free if absent). 0: the final rest is the
  /// equilibrium of the feedforward (15) (k = 1: the thrust normal to the load
  /// that zeroes w(L) is unique), the one the paper's controllers hold after T.
  std::optional<double> target_tip_deflection;
  /// bounds.min_height (m, world y): no arm joint and no checked load point
  /// (MagmasOutputs::height_points) below it at any collocation point. Absent: unchecked.
  std::optional<double> min_height;
  std::vector<TipWaypoint> waypoints;
  PlanWeights weights;
  Eigen::VectorXd joint_angle_lower, joint_angle_upper;  ///< rad, dim n
  Eigen::VectorXd joint_velocity_max;                    ///< rad/s, dim n
  Eigen::VectorXd torque_max;                            ///< N m, dim n
  Eigen::VectorXd thrust_max;                            ///< N, dim k (from the system config unless given)
  Eigen::VectorXd thrust_min;                            ///< N, dim k
  int elbow = 1;            ///< IK branch of the initial pose and the guess (+1: theta_2 <= 0)
  SolverOptions solver;
  std::string source = "<task>";  ///< file name, for messages
};

/// Static equilibrium of the paper's feedforward (15) at arm angles theta (dim n):
/// q = (theta, delta) (dim n+m) and u = (tau, f) (dim n + 2k). Needs m >= 1, k >= 1.
struct StaticEquilibrium {
  Eigen::VectorXd q, u;
};
StaticEquilibrium static_equilibrium(const MagmasModel& model, const Eigen::VectorXd& theta);

/// Rigid-load inverse kinematics of a 3-link arm: tip pose (x, y (m), load angle (rad))
/// -> theta (rad, dim 3). Throws InputError naming the pose if it is out of reach, or if n != 3.
Eigen::Vector3d rigid_tip_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& tip_pose,
                                             int elbow = 1);

/// The MAGMaS point function (outputs above). torque_max dim n, thrust_max dim k
/// (cost scales), f_static dim 2k. `method`: how the exact Hessian is computed
/// (point_function.hpp; the default is the fast second-order adjoint).
std::unique_ptr<PointFunction> make_magmas_point_function(
    const MagmasModel& model, const PlanWeights& w, const Eigen::VectorXd& torque_max,
    const Eigen::VectorXd& thrust_max, const Eigen::VectorXd& f_static,
    HessianMethod method = HessianMethod::kSecondOrderAdjoint);

/// Output indices of the MAGMaS point function.
struct MagmasOutputs {
  int nx, cost, tip_x, tip_y, tip_angle, thrust_sq0, tip_deflection, load_angle, height0, heights;
  explicit MagmasOutputs(const MagmasModel& m)
      : nx(2 * m.nq()), cost(nx), tip_x(nx + 1), tip_y(nx + 2), tip_angle(nx + 3), thrust_sq0(nx + 4),
        tip_deflection(nx + 4 + m.k()), load_angle(nx + 5 + m.k()), height0(nx + 6 + m.k()),
        heights(m.n() + 4 + m.k()) {}
  /// Number of outputs.
  int size() const { return height0 + heights; }
};

/// The points whose height y the outputs height0 .. height0 + heights - 1 give, in
/// that order: arm joint i (the far end of link i, i = 1..n: elbow, wrist, end
/// effector / clamp), then load points at distance x (m) from the clamp along the
/// load (deflected: p_e + R (x, w(x))). `name` is for messages ("elbow", "load tip").
struct HeightPoint {
  std::string name;
  int joint = -1;    ///< arm joint index 1..n, or -1 for a load point
  double x = 0.0;    ///< load point, m from the clamp
};
std::vector<HeightPoint> height_points(const MagmasModel& model);

/// A fact about a converged plan that questions its accuracy or optimality.
/// code: "grid_resolution" (h omega_max > 2, h the spacing of the collocation
/// points: T/N trapezoidal, T/(2N) Hermite-Simpson; the highest mode is sampled
/// fewer than pi times per period), "final_time_on_bound" (a free T ended within
/// 1e-5 relative of horizon.min or horizon.max: the optimum may lie beyond it),
/// "large_final_deflection" (no target.tip_deflection and |w(L)| at T above
/// 0.05 L, where the small-deflection Euler-Bernoulli model is no longer accurate);
/// plan() adds "replay_failed" when the simulator replay with the ReplayFeedback does
/// not end with status kSuccess (blow-up, or kInaccurate: its energy balance is off).
struct PlanWarning {
  std::string code, message;
};
/// Warnings of a solved task (`s`: its solution; the grid warning needs only the task).
std::vector<PlanWarning> plan_warnings(const MagmasModel& model, const PlanTask& task, const CollocationResult& s);
/// h omega_max of the task's grid (see PlanWarning), dimensionless.
double grid_omega_h(const MagmasModel& model, const PlanTask& task);

/// A transcribed task: the problem, the point function and the initial guess.
struct TranscribedTask {
  CollocationProblem problem;
  std::unique_ptr<PointFunction> point_function;
  CollocationGuess guess;
  StaticEquilibrium initial;
};
/// Throws InputError (naming the task file and key) on a task the system cannot
/// do before any solve: an unreachable initial or target pose, bounds of the
/// wrong size, an initial hold thrust above thrust_max, a start pose or target
/// below bounds.min_height, sizes other than n = 3, k = 1, m in {1, 2}.
TranscribedTask transcribe(const MagmasModel& model, const PlanTask& task);

/// Joint-space PD on the deviation from the plan, added to the planned torques
/// during a replay: tau = tau_plan(t) + kp (theta_plan(t) - theta) + kd (thetadot_plan(t) - thetadot).
/// Zero gains: a pure open-loop replay. Why a feedback at all: the arm holding
/// the load is open-loop unstable (the paper's system linearised at the rest
/// pose of rest_to_rest.yaml has a real eigenvalue of +5.5 1/s: e^16 over 3 s),
/// so any plan error, even 1e-8, grows to O(1) in an open-loop replay. The PD
/// only corrects deviations: it does nothing to an exact plan, and the replay
/// error then measures the plan's own error, which shrinks with N. Gains: a
/// ~5 Hz joint loop; much stiffer ones (kp = 2000) interact with the 2 kHz hold
/// and the load modes and destabilise the replay.
struct ReplayFeedback {
  double kp = 0.0;  ///< N m/rad, every joint
  double kd = 0.0;  ///< N m s/rad, every joint
  static ReplayFeedback stabilising() { return {200.0, 20.0}; }
};

/// Planned controls as a simulator controller: at tick t it applies the
/// transcription's interpolation (interpolate_control) at the middle of the
/// hold, t + h/2 (h = 1/control_rate), which makes the zero-order hold second
/// order; thrust lambda_j = |f_j|, and the attitude rate that brings theta_ar_j
/// onto the planned direction atan2(-fx, fy) at the next tick; plus the
/// ReplayFeedback on the joints (interpolate_state). After T the final controls
/// are held. Records the tip deflection at each tick.
class PlannedControls final : public sim::Controller {
 public:
  PlannedControls(const MagmasModel& model, const CollocationResult& plan, double control_rate,
                  ReplayFeedback feedback = {});
  void compute(double t, const sim::SimState& state, sim::Command& u) override;
  /// Simulation time t0 (s) at which the plan's time 0 starts (default 0): compute(t)
  /// then reads the plan at t - t0 (the receding-horizon plans of the NMPC).
  void set_time_origin(double t0) { t0_ = t0; }
  /// Stop recording tick_time / tick_tip_deflection (long closed-loop runs).
  void set_recording(bool on) { record_ = on; }
  const std::vector<double>& tick_time() const { return tick_t_; }
  const std::vector<double>& tick_tip_deflection() const { return tick_w_; }
  /// Planned attitude of robot j at time t (rad).
  double planned_attitude(double t, int j);

 private:
  const MagmasModel& model_;
  const CollocationResult& plan_;
  double h_;
  ReplayFeedback fb_;
  double t0_ = 0.0;
  bool record_ = true;
  Eigen::VectorXd u_, u_next_, x_;
  std::vector<double> tick_t_, tick_w_;
};

/// Replay of a plan through lib's simulator (RK4, dt = 1/control_rate), from the
/// plan's x_0 with the robots along the planned thrust directions.
struct SimulatorReplay {
  sim::SimulationResult simulation;
  double final_state_error = 0.0;     ///< |(q, qdot)_sim(T) - x_N|_inf
  double max_tip_deflection_difference = 0.0;  ///< m, max over the plan's points of |w_sim - w_plan|
};
SimulatorReplay replay_in_simulator(const MagmasModel& model, const CollocationResult& plan,
                                    double control_rate = 2000.0, ReplayFeedback feedback = {});

struct PlanReport {
  CollocationResult solution;        ///< status, iterations, objective, violation, solve time, trajectory
  /// Through the simulator (only if the solve succeeded): with the stabilising
  /// ReplayFeedback (`replay`, the plan's check) and purely open loop (`open_loop`).
  SimulatorReplay replay, open_loop;
  bool replayed = false;
  double max_tip_deflection = 0.0;   ///< m, over the plan's points
  double peak_thrust = 0.0;          ///< N, max_j,p |f_j|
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

#pragma once
/// \file magmas_controllers.hpp
/// The paper's controllers (Sec. IV; docs/paper-corrections.md C14-C17) as simulator feedback laws.
///
/// Manipulator (Sec. IV-A). With e = xi - xi_d, xi = (p_e, theta_bar_e) (m, m, rad),
/// xi' = J th', xi'' = J th'' + Jdot th' (J = J_xi, 3 x n, rows m/rad, m/rad, 1),
/// the workspace control (12) imposes
///     Lambda e'' + D_e e' + K_e e = 0,   Lambda = (J M_bar^-1 J^T)^-1
/// on the arm while the load vibrates (for n = 3 Lambda = J^-T M_bar J^-1, the
/// paper's M_xi_bar). Eliminating delta'' from the modal rows of (10),
/// M_dt th'' + M_dd de'' + h_d = b_d, gives the arm's reduced dynamics
///     M_bar th'' + h_t - M_td M_dd^-1 (h_d - b_d) = tau + b_t,
///     M_bar = M_tt - M_td M_dd^-1 M_dt,   h = C qdot + g + K q + D qdot,
/// (b = the thrusts' generalised force), and the joint torque of (12) is
///     tau = M_bar J^+ (xi_d'' - Jdot th') - J^T (D_e e' + K_e e)
///           - M_bar N d_N th'                                   (n > 3 only)
///           + h_t - M_td M_dd^-1 (h_d - b_d) - b_t,
///     J^+ = J^T (J J^T)^-1 (= J^-1 for n = 3),   N = I - J^+ J  (n x n, 0 for n = 3),
/// i.e. for n = 3 eq. (12) premultiplied by J_xi^T (its terms C_xi_bar xi', -C_xi_delta
/// delta', -M_xi_delta Kbar delta, g_bar and the thrust compensation are all inside
/// h and b). Derivation for any n >= 3: inserting tau in the reduced dynamics cancels
/// h, b and the load coupling, leaving
///     th'' = J^+ (xi_d'' - Jdot th') - M_bar^-1 J^T (D_e e' + K_e e) - N d_N th';
/// premultiplied by J, with J J^+ = I and J N = 0 (J^+ is a right inverse of the
/// full-row-rank J), e'' = J th'' + Jdot th' - xi_d'' = -J M_bar^-1 J^T (D_e e' + K_e e),
/// which is the closed loop above: the null-space term does not disturb the task.
/// In the null space (N J^+ = 0, N^2 = N), once e = e' = 0,
///     (N th')' = -d_N N th' + N' th',
/// so the self-motion N th' decays at the rate d_N (ControlGains::null_space_damping,
/// 1/s) up to the term N' th', quadratic in the joint rates; without it (d_N = 0) the
/// self-motion of a redundant arm is undamped. J^+ is the minimum-norm right
/// inverse, the same as the references' th'_ref = J^+ xi_d' (trajectory.hpp).
/// docs/paper-corrections.md C14 applies to the PD terms too:
/// they enter with a minus sign for e = xi - xi_d.
/// The PD control of [18] (controller 3) keeps the same D_e, K_e and the
/// feedforward M_bar J^+ xi_d'', the null-space damping (n > 3), the reduced gravity g_t - M_td M_dd^-1 g_d and
/// the thrust compensation, and drops the velocity-product (Coriolis, Jdot) and
/// elastic-coupling compensations: the arm then dissipates vibration energy
/// through D_e (the only damping controller 3 has).
///
/// Aerial robots (Sec. IV-C). Attitude: d theta_ar/dt = d theta_e^d/dt +
/// k (theta_e^d + theta_l - theta_ar). Gravity-deflection feedforward (15),
/// for k robots the least-norm thrusts that zero the tip deflection at static
/// equilibrium, c (B_d lambda - g_d) = 0 with c = Phi(L) K^-1 (for k = 1 exactly
/// (15): lambda = (c b)^-1 c g_d), and the equilibrium it implies,
/// delta_e = K^-1 (B_d lambda_ff - g_d) (Phi(L) delta_e = 0). Vibration
/// suppression (19): lambda = lambda_ff - K_lqr [delta' ; delta - delta_e]
/// (u = -K x, docs/paper-corrections.md C14), K_lqr the LQR gain of (16) at theta_ar^L = 0 (the
/// attitude loop keeps it there), weights from ControlGains.
///
/// Preconditions: n >= 3 (a planar pose has three degrees of freedom; n = 3 is the
/// paper's non-redundant arm, computed with J^-1 by an LU of the 3 x 3 J exactly as
/// before the generalisation), m >= 1, k >= 1. A singular J_xi (smallest singular
/// value below kSingularJacobian = 1e-6, in m for a unit joint rate) throws
/// NumericalError naming the time and the configuration. compute() does not allocate
/// (workspaces sized for the model's n, m, k in the constructor).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <functional>

#include "magmas/control/control_gains.hpp"
#include "magmas/control/riccati.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::control {

/// The three controllers of the paper's study (docs/paper-corrections.md C17).
enum class PaperController {
  kProposed,         ///< 1) workspace control (12) + LQR vibration suppression (19)
  kFeedforwardOnly,  ///< 2) workspace control (12) + gravity-deflection feedforward (15)
  kPdBaseline,       ///< 3) PD control of [18] + feedforward (15)
};
const char* to_string(PaperController c);
const char* short_name(PaperController c);  ///< "proposed", "feedforward", "pd"

/// Gravity-deflection feedforward (15) at the current state, from the modal
/// gravity g_d (dim m) and the modal thrust map B_d (m x k, = Phi(x_j)^T
/// cos theta_j^L): writes lambda_ff (dim k) and delta_e (dim m).
/// Throws NumericalError if c B_d vanishes (a robot at a node of every mode's
/// combination, or thrust along the load).
void gravity_deflection_feedforward(const MagmasModel& model, const Eigen::Ref<const Eigen::VectorXd>& g_delta,
                                    const Eigen::Ref<const Eigen::MatrixXd>& B_delta,
                                    Eigen::Ref<Eigen::VectorXd> lambda_ff, Eigen::Ref<Eigen::VectorXd> delta_e);

/// The continuous LQR problem of (19): (16) at theta_ar^L = 0 with the load's
/// modal damping, x = [delta' ; delta - delta_e] (dim 2m), u = lambda - lambda_ff
/// (dim k), weights Q = diag(q_v I, q_d Kbar) (2m x 2m), R = r I (k x k).
struct VibrationLqrProblem {
  Eigen::MatrixXd F, G, Q, R;
};
VibrationLqrProblem vibration_lqr_problem(const MagmasModel& model, const ControlGains& gains);

/// LQR of the linearised deflection dynamics (16) with the weights of `gains`.
LqrResult vibration_lqr(const MagmasModel& model, const ControlGains& gains);

/// Diagnostics of the last compute() call.
struct ControllerDiagnostics {
  Eigen::Vector3d xi = Eigen::Vector3d::Zero();       ///< end-effector pose
  Eigen::Vector3d xi_d = Eigen::Vector3d::Zero();     ///< desired pose
  Eigen::Vector3d error = Eigen::Vector3d::Zero();    ///< e = xi - xi_d
  Eigen::VectorXd lambda_ff;                          ///< feedforward thrusts (15), N, dim k
  Eigen::VectorXd delta_e;                            ///< equilibrium deflection, dim m
};

/// Replaceable vibration-suppression law (the hook for MPC, ocp/linear_mpc.hpp).
/// Arguments: t (s); x = [delta' ; delta - delta_e] (dim 2m, the state of (16)
/// at the measured state); lambda_ff (15) (N, dim k); the thrust bounds
/// lambda_min, lambda_max (N, dim k, config.aerial_robots); writes the thrusts
/// lambda (N, dim k, arrives sized k). Without a law, (19):
/// lambda = lambda_ff - K_lqr x. Whatever the law returns, the arm's thrust
/// compensation uses it clamped to the bounds (as the simulator applies it).
using VibrationLaw =
    std::function<void(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda_ff,
                       const Eigen::VectorXd& lambda_min, const Eigen::VectorXd& lambda_max, Eigen::VectorXd& lambda)>;

/// One of the paper's controllers as a sim::Controller, tracking the end-effector
/// reference `reference(t)`.
class PaperMagmasController final : public sim::Controller {
 public:
  using Reference = std::function<PoseReference(double)>;
  /// Smallest singular value of J_xi (3 x n) below which compute() throws.
  static constexpr double kSingularJacobian = 1e-6;
  /// Keeps a reference to `model`. Throws InputError on n < 3, m = 0 or k = 0,
  /// non-positive K_e, D_e or a negative null_space_damping, and NumericalError if
  /// the LQR cannot be computed.
  PaperMagmasController(const MagmasModel& model, const ControlGains& gains, PaperController which,
                        Reference reference);
  void compute(double t, const sim::SimState& state, sim::Command& u) override;

  const ControllerDiagnostics& diagnostics() const { return diag_; }
  /// The model's terms at the state of the last compute() call: forward_kinematics(q, qdot)
  /// (positions, velocities, cos_l, sin_l, ...), C qdot (coriolis), g (gravity), B(q, theta_ar)
  /// (input_matrix) and the arm block of M (upper triangle of mass_matrix's top-left n x n; not
  /// the rest of M). For an observer of the same tick, so that it need not compute them again.
  const MagmasData<double>& kinematics() const { return data_; }
  /// kinematics() for the simulator's first RK4 stage (sim::Controller::state_terms), when
  /// `model` is this controller's model and compute() has run.
  const MagmasData<double>* state_terms(const MagmasModel& model) const override {
    return &model == &model_ && computed_ ? &data_ : nullptr;
  }
  const Eigen::MatrixXd& lqr_gain() const { return K_lqr_; }  ///< k x 2m
  PaperController which() const { return which_; }
  /// Replaces (19) by `law` (an empty function restores (19)). Only for
  /// kProposed: throws InputError for the controllers without vibration feedback.
  void set_vibration_law(VibrationLaw law);
  const Eigen::VectorXd& thrust_min() const { return lambda_min_; }  ///< N, dim k
  const Eigen::VectorXd& thrust_max() const { return lambda_max_; }  ///< N, dim k

 private:
  template <int kN>
  void compute_n(double t, const sim::SimState& state, sim::Command& u);  ///< kN = n (3) or -1 (any n)

  const MagmasModel& model_;
  ControlGains gains_;
  PaperController which_;
  Reference reference_;
  VibrationLaw vibration_law_;  ///< empty: (19)
  MagmasData<double> data_;
  Eigen::MatrixXd K_lqr_;
  Eigen::VectorXd lambda_min_, lambda_max_;
  // Workspaces (sized once).
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_;  ///< 3 x n
  Eigen::Matrix3d J3_;                          ///< J_ for n = 3 (the square path)
  Eigen::Matrix3d J_inv_;                       ///< its inverse (cofactors; cheaper than an LU for 3 x 3)
  Eigen::LLT<Eigen::Matrix3d> JJt_llt_;         ///< of J J^T (n > 3)
  Eigen::VectorXd acc_, null_rate_;             ///< n
  Eigen::MatrixXd Mbar_;                        ///< n x n, M_tt - M_td M_dd^-1 M_dt
  Eigen::VectorXd h_t_, h_d_, b_t_, b_d_, r_d_, lambda_, lambda_applied_, x_tilde_, tau_;
  ControllerDiagnostics diag_;
  bool computed_ = false;  ///< compute() has filled data_ (state_terms)
};

}  // namespace magmas::control

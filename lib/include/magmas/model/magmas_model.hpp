#pragma once
/// \file magmas_model.hpp
/// The planar MAGMaS multibody model (paper Sec. III, eq. (10); docs/paper-corrections.md C3-C6):
/// an n-link planar ground arm, a flexible Euler-Bernoulli load clamped to its
/// end-effector (m assumed modes), and k aerial robots attached to the load as
/// point masses producing thrusts. Model/Data split in the style of Pinocchio:
///
///  - `MagmasModel` is immutable and holds double constants only (link
///    parameters, the ModalBeam, mass moments, phi/phi' at the robots and at
///    the tip, K, D, gravity, the actuator limits). Built once from a validated
///    SystemConfig, which it does not keep: everything a user of the model
///    needs from the description is a field here.
///  - `MagmasData<Scalar>` holds every buffer an algorithm writes, sized once
///    from the model; algorithms (magmas/model/dynamics.hpp) are free function
///    templates `algo(model, data, q, ...)` that write into `data` and do not
///    allocate for Scalar = double (AD scalars with dynamic derivative vectors
///    allocate inside their own arithmetic, which is theirs, not ours).
///
/// Conventions (SI units, radians throughout):
///  - q = [theta (n); delta (m)]: theta_1 from the world x axis, theta_i
///    relative to link i-1; delta the modal coordinates of eq. (2).
///    qdot likewise, dim n+m.
///  - World frame W: x horizontal, y up, gravity g along -y. Arm base at the origin.
///  - theta_bar_i = sum_{j<=i} theta_j; end-effector pose xi = (p_e, theta_bar_e),
///    theta_bar_e = theta_bar_n.
///  - Load frame L at p_e, rotated by theta_bar_l = theta_bar_e + clamp_angle.
///    A load point at x in [0, L] is p_f(x) = p_e + R(theta_bar_l) r(x),
///    r(x) = [x; w(x)], w(x) = Phi(x) delta.
///  - Equation of motion (all terms on the left but the inputs; docs/model.md):
///      M(q) qddot + C(q,qdot) qdot + g(q) + K q + D qdot = B(q, theta_ar) u + tau_ext
///    with K = blkdiag(0_n, diag(omega_i^2)), D = blkdiag(0_n, diag(2 zeta_i omega_i)),
///    u = [tau (n), N m; lambda (k), N], theta_ar the k absolute attitudes of
///    the aerial robots (rad, from the world x axis to the body x axis; thrust
///    along the body y axis: f_j = lambda_j [-sin; cos](theta_ar_j)).
///
/// The ModalBeam is built with ALL robot masses at their positions, so the
/// modal mass block is the identity (docs/paper-corrections.md C5) and the robots' translational
/// kinetic and gravitational energies are part of the load's closed-form
/// integrals over mu(dx) = rhoA dx + sum_k m_k delta(x - x_k). The rotational
/// kinetic energy of the robots drops out (passive joint at their CoM, docs/paper-corrections.md C3).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/model/system_config.hpp"

namespace magmas {

/// The constant modal block Pt = P + diag(extra) of the mass matrix M (extra = 0) or of a
/// modified mass matrix (a semi-implicit integrator adds h/2 D + h^2/4 K, simulator.hpp),
/// with what the Schur-complement solve of M qddot = rhs needs (dynamics.hpp,
/// "Structured solve"): Pt^-1, Pt^-1 a, Pt^-1 b and G = [a b]^T Pt^-1 [a b] (2 x 2).
/// P = int Phi^T Phi dmu is the identity up to the quadrature's rounding (the modes are
/// mass-normalised with the robots' masses included, docs/paper-corrections.md C5); build()
/// does not assume it: it measures the off-diagonal part of Pt and takes the diagonal path
/// only when every off-diagonal entry is below kDiagonalTolerance times the smallest
/// diagonal one (then the solve differs from the dense one by less than that relative
/// amount), else it keeps the dense inverse.
struct ModalBlock {
  /// Off-diagonal entries below this times min diag(Pt) are treated as zero: they are the
  /// quadrature's rounding (measured 2e-15 at m = 2, 1e-13 at m = 30 for the paper's load).
  static constexpr double kDiagonalTolerance = 1e-12;
  int m = 0;
  bool diagonal = true;       ///< Pt treated as diagonal (see above)
  double max_offdiagonal = 0.0;  ///< measured max |Pt_ij|, i != j (0 for m <= 1)
  Eigen::VectorXd diag;       ///< diag(Pt), dim m
  Eigen::VectorXd diag_inv;   ///< 1 / diag(Pt), dim m (diagonal path)
  Eigen::MatrixXd inverse;    ///< Pt^-1, m x m (dense path; empty on the diagonal path)
  Eigen::VectorXd inv_a, inv_b;  ///< Pt^-1 a, Pt^-1 b, dim m
  double gaa = 0.0, gab = 0.0, gbb = 0.0;  ///< a^T Pt^-1 a, a^T Pt^-1 b, b^T Pt^-1 b

  /// From the moments (P, a, b) plus diag(extra) (dim m, or empty for none).
  /// Throws NumericalError if Pt is not symmetric positive definite.
  static ModalBlock build(const MassMoments& moments, const Eigen::VectorXd& extra = Eigen::VectorXd());
};

/// Constants of the MAGMaS model. Immutable after build(); cheap to share by
/// const reference across threads (no hidden caches).
class MagmasModel {
 public:
  MagmasModel() = default;

  /// Validates `config` (throws InputError naming the key) and builds the
  /// ModalBeam with all aerial robot masses (throws what ModalBeam::build throws).
  static MagmasModel build(const SystemConfig& config, ModalMethod method = ModalMethod::kAuto);

  int n() const { return n_; }    ///< arm joints, >= 1
  int m() const { return m_; }    ///< load modes, >= 0
  int k() const { return k_; }    ///< aerial robots, >= 0
  int nq() const { return n_ + m_; }  ///< dim q = dim qdot = n + m
  int nu() const { return n_ + k_; }  ///< dim u = n + k

  const ModalBeam& beam() const { return beam_; }
  double gravity() const { return gravity_; }  ///< g, m/s^2, along -y

  // Arm (dim n each).
  const Eigen::VectorXd& link_mass() const { return link_mass_; }        ///< kg
  const Eigen::VectorXd& link_length() const { return link_length_; }    ///< m
  const Eigen::VectorXd& link_com() const { return link_com_; }          ///< m from proximal joint
  const Eigen::VectorXd& link_inertia() const { return link_inertia_; }  ///< kg m^2 about CoM
  /// |tau_i| <= torque_limit()(i), N m, dim n; +infinity for every joint when the
  /// system has no torque limits (SystemConfig::torque_limit empty).
  const Eigen::VectorXd& torque_limit() const { return torque_limit_; }
  /// True when the system has torque limits (then every entry of torque_limit() is finite).
  bool has_torque_limit() const { return has_torque_limit_; }

  // Load.
  double load_length() const { return load_length_; }  ///< L, m
  double clamp_angle() const { return clamp_angle_; }  ///< theta_l, rad
  double load_EI() const { return load_EI_; }          ///< bending stiffness EI, N m^2
  double load_rhoA() const { return load_rhoA_; }      ///< linear density rhoA, kg/m
  /// Moments over mu: mass (kg), first (kg m), second (kg m^2), a = int phi dmu,
  /// b = int x phi dmu (dim m), P = int phi phi^T dmu (m x m, ~identity).
  const MassMoments& moments() const { return beam_.moments(); }
  const Eigen::VectorXd& omega() const { return omega_; }            ///< rad/s, dim m
  const Eigen::VectorXd& stiffness_diag() const { return k_diag_; }  ///< omega_i^2, 1/s^2, dim m
  const Eigen::VectorXd& damping_diag() const { return d_diag_; }    ///< 2 zeta_i omega_i, 1/s, dim m
  const Eigen::VectorXd& damping_ratio() const { return zeta_; }     ///< modal damping ratios zeta_i, dim m
  const Eigen::VectorXd& phi_tip() const { return phi_tip_; }        ///< Phi(L), dim m
  const Eigen::VectorXd& dphi_tip() const { return dphi_tip_; }      ///< Phi'(L), dim m

  // Aerial robots (dim k / m x k).
  const Eigen::VectorXd& robot_position() const { return robot_x_; }  ///< x_j, m from the clamp
  const Eigen::VectorXd& robot_mass() const { return robot_mass_; }   ///< kg
  const Eigen::MatrixXd& phi_robot() const { return phi_robot_; }     ///< column j = Phi(x_j)^T, m x k
  const Eigen::VectorXd& thrust_min() const { return thrust_min_; }   ///< lambda_min_j, N
  const Eigen::VectorXd& thrust_max() const { return thrust_max_; }   ///< lambda_max_j, N (> thrust_min_j)

  /// The modal block P of M and the constants of the structured solve (ModalBlock).
  const ModalBlock& modal_block() const { return modal_block_; }

  /// (n+m) x (n+m) stiffness matrix blkdiag(0, diag(omega^2)) (allocates; for reports).
  Eigen::MatrixXd stiffness_matrix() const;
  /// (n+m) x (n+m) damping matrix blkdiag(0, diag(2 zeta omega)) (allocates; for reports).
  Eigen::MatrixXd damping_matrix() const;

 private:
  ModalBeam beam_;
  int n_ = 0, m_ = 0, k_ = 0;
  double gravity_ = 0.0;
  Eigen::VectorXd link_mass_, link_length_, link_com_, link_inertia_, torque_limit_;
  bool has_torque_limit_ = false;
  double load_length_ = 0.0, clamp_angle_ = 0.0, load_EI_ = 0.0, load_rhoA_ = 0.0;
  Eigen::VectorXd omega_, k_diag_, d_diag_, zeta_, phi_tip_, dphi_tip_;
  Eigen::VectorXd robot_x_, robot_mass_, thrust_min_, thrust_max_;
  Eigen::MatrixXd phi_robot_;
  ModalBlock modal_block_;
};

/// Every buffer the algorithms of dynamics.hpp write, for one scalar type.
/// Sized once from a model; pass the same model to every algorithm using it.
/// Fields are documented with the algorithm that fills them.
template <typename Scalar>
struct MagmasData {
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Matrix2X = Eigen::Matrix<Scalar, 2, Eigen::Dynamic>;
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit MagmasData(const MagmasModel& model)
      : n(model.n()), m(model.m()), k(model.k()) {
    const int nq = model.nq(), nu = model.nu();
    theta_bar.resize(n);
    cos_bar.resize(n);
    sin_bar.resize(n);
    joint_position.resize(2, n + 1);
    com_position.resize(2, n);
    delta.resize(m);
    d_load.resize(2, n);
    joint_velocity.resize(2, n + 1);
    com_velocity.resize(2, n);
    com_velocity_rel.resize(2, n);
    omega.resize(n);
    u_load.resize(2, n);
    deltadot.resize(m);
    thetadot.resize(n);
    zero_force = VectorX::Zero(nq);
    mass_matrix.resize(nq, nq);
    coriolis_matrix.resize(nq, nq);
    coriolis.resize(nq);
    gravity.resize(nq);
    input_matrix.resize(nq, nu);
    qddot.resize(nq);
    rhs.resize(nq);
    mass_factor.resize(nq, nq);
    mass_factor.setZero();
    schur.resize(n, n);
    schur.setZero();
    schur_factor.resize(n, n);
    schur_factor.setZero();
    schur_rhs.resize(n);
    modal_work.resize(m);
    a.resize(m);
    b.resize(m);
    P.resize(m, m);
    Pdelta.resize(m);
    Pdeltadot.resize(m);
    phi_x.resize(m);
    dphi_x.resize(m);
    cos_clamp = std::cos(model.clamp_angle());
    sin_clamp = std::sin(model.clamp_angle());
    // Model constants as Scalar, so that algorithms do not cast (allocate) per call.
    const MassMoments& mo = model.moments();
    for (int i = 0; i < m; ++i) {
      a(i) = Scalar(mo.phi(i));
      b(i) = Scalar(mo.x_phi(i));
      for (int j = 0; j < m; ++j) P(i, j) = Scalar(mo.phi_phi(i, j));
    }
    mass_matrix.setZero();
    coriolis_matrix.setZero();
    coriolis.setZero();
    gravity.setZero();
    input_matrix.setZero();
    for (int i = 0; i < n; ++i) input_matrix(i, i) = Scalar(1.0);  // joint torques: [I; 0] (constant)
    qddot.setZero();
    rhs.setZero();
    delta.setZero();
    deltadot.setZero();
  }

  int n, m, k;

  // --- forward_kinematics(model, data, q) ---
  VectorX theta_bar;        ///< absolute link angles, rad, dim n
  VectorX cos_bar, sin_bar; ///< cos/sin theta_bar, dim n
  Matrix2X joint_position;  ///< column i = p_{i+1}, world, m; column 0 the base, column n = p_e
  Matrix2X com_position;    ///< column i = p_{c,i+1}, world, m
  Scalar theta_bar_l{};     ///< absolute load-frame angle theta_bar_e + clamp_angle, rad
  Scalar cos_l{}, sin_l{};  ///< cos/sin theta_bar_l
  Scalar a_delta{};         ///< a^T delta (kg m)
  Scalar dPd{};             ///< delta^T P delta (kg m^2)
  VectorX delta;            ///< copy of the modal coordinates q(n:), dim m
  Matrix2X d_load;          ///< column j = R^T (p_e - p_j) (load frame), m

  // --- forward_kinematics(model, data, q, qdot) additionally ---
  Matrix2X joint_velocity;  ///< column i = d/dt p_{i+1}, world, m/s
  Matrix2X com_velocity;    ///< column i = d/dt p_{c,i+1}, world, m/s
  Matrix2X com_velocity_rel;  ///< work of coriolis_vector_from_kinematics
  VectorX omega;            ///< absolute link angular rates, rad/s, dim n (omega(n-1) = load rate)
  Matrix2X u_load;          ///< column j = R^T (v_e - v_j) (load frame), m/s
  Scalar a_deltadot{};      ///< a^T deltadot
  Scalar dPdd{};            ///< delta^T P deltadot
  Scalar ddPdd{};           ///< deltadot^T P deltadot
  VectorX deltadot;         ///< copy of qdot(n:), dim m
  VectorX thetadot;         ///< copy of qdot(0:n), dim n

  // --- algorithm outputs ---
  MatrixX mass_matrix;      ///< M(q), (n+m) x (n+m), compute_mass_matrix
  MatrixX coriolis_matrix;  ///< C(q, qdot) (Christoffel), (n+m) x (n+m), compute_coriolis
  VectorX coriolis;         ///< C(q, qdot) qdot, dim n+m, compute_coriolis
  VectorX gravity;          ///< g(q) = dU_g/dq, dim n+m, compute_gravity
  MatrixX input_matrix;     ///< B(q, theta_ar), (n+m) x (n+k), compute_input_matrix
  VectorX qddot;            ///< forward_dynamics result, dim n+m
  VectorX rhs;              ///< forward_dynamics right-hand side (work)
  VectorX zero_force;       ///< zeros, dim n+m: tau_ext of forward_dynamics without external force
  MatrixX mass_factor;      ///< upper Cholesky factor U of M = U^T U (forward_dynamics_dense; lower part unused)
  MatrixX schur;            ///< Schur complement S of the modal block, n x n, upper triangle (forward_dynamics)
  MatrixX schur_factor;     ///< upper Cholesky factor of S (forward_dynamics)
  VectorX schur_rhs;        ///< right-hand side of S thetaddot = s, dim n (work)
  VectorX modal_work;       ///< Pt^-1 (modal rows of the rhs), dim m (work)

  // --- constants as Scalar and work ---
  double cos_clamp = 1.0, sin_clamp = 0.0;  ///< cos/sin of the clamp angle theta_l
  VectorX a, b;              ///< a = int phi dmu, b = int x phi dmu, dim m
  MatrixX P;                 ///< int phi phi^T dmu, m x m
  VectorX Pdelta, Pdeltadot; ///< P delta, P deltadot (work)
  Eigen::VectorXd phi_x, dphi_x;  ///< Phi(x), Phi'(x) at a queried load point (double work)
};

}  // namespace magmas

// MagmasModel::build: constants of the planar MAGMaS model from a validated
// SystemConfig. See magmas/model/magmas_model.hpp.
#include "magmas/model/magmas_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "magmas/core/error.hpp"

namespace magmas {

MagmasModel MagmasModel::build(const SystemConfig& config, ModalMethod method) {
  require_valid(config.validate());
  MagmasModel md;
  md.n_ = config.n();
  md.m_ = config.m();
  md.k_ = config.k();
  md.gravity_ = config.gravity;

  md.link_mass_.resize(md.n_);
  md.link_length_.resize(md.n_);
  md.link_com_.resize(md.n_);
  md.link_inertia_.resize(md.n_);
  for (int i = 0; i < md.n_; ++i) {
    const LinkConfig& l = config.links[static_cast<std::size_t>(i)];
    md.link_mass_(i) = l.mass;
    md.link_length_(i) = l.length;
    md.link_com_(i) = l.com;
    md.link_inertia_(i) = l.inertia;
  }
  md.has_torque_limit_ = !config.torque_limit.empty();
  md.torque_limit_ = Eigen::VectorXd::Constant(md.n_, std::numeric_limits<double>::infinity());
  if (md.has_torque_limit_)
    for (int i = 0; i < md.n_; ++i) md.torque_limit_(i) = config.torque_limit[static_cast<std::size_t>(i)];

  md.load_length_ = config.load.length;
  md.clamp_angle_ = config.load.clamp_angle;
  md.load_EI_ = config.load.EI;
  md.load_rhoA_ = config.load.rhoA;

  // All robot masses go into the beam, so that the modal mass is the identity
  // and the robots' translational energies are in the mass moments (docs/paper-corrections.md C5).
  std::vector<PointMass> masses;
  masses.reserve(config.aerial_robots.size());
  md.robot_x_.resize(md.k_);
  md.robot_mass_.resize(md.k_);
  md.thrust_min_.resize(md.k_);
  md.thrust_max_.resize(md.k_);
  for (int j = 0; j < md.k_; ++j) {
    const AerialRobotConfig& r = config.aerial_robots[static_cast<std::size_t>(j)];
    masses.push_back(PointMass{r.position, r.mass});
    md.robot_x_(j) = r.position;
    md.robot_mass_(j) = r.mass;
    md.thrust_min_(j) = r.thrust_min;
    md.thrust_max_(j) = r.thrust_max;
  }
  md.beam_ = ModalBeam::build(BeamProperties{config.load.length, config.load.EI, config.load.rhoA}, masses,
                              md.m_, method);

  md.omega_ = md.beam_.omega();
  md.k_diag_ = md.omega_.array().square().matrix();
  md.d_diag_.resize(md.m_);
  md.zeta_.resize(md.m_);
  for (int i = 0; i < md.m_; ++i) {
    md.zeta_(i) = config.load.damping_ratio[static_cast<std::size_t>(i)];
    md.d_diag_(i) = 2.0 * config.load.damping_ratio[static_cast<std::size_t>(i)] * md.omega_(i);
  }

  md.phi_tip_.resize(md.m_);
  md.dphi_tip_.resize(md.m_);
  md.phi_robot_.resize(md.m_, md.k_);
  if (md.m_ > 0) {
    md.beam_.shape_row(md.load_length_, md.phi_tip_, 0);
    md.beam_.shape_row(md.load_length_, md.dphi_tip_, 1);
    for (int j = 0; j < md.k_; ++j) md.beam_.shape_row(md.robot_x_(j), md.phi_robot_.col(j), 0);
  }
  md.modal_block_ = ModalBlock::build(md.beam_.moments());
  return md;
}

ModalBlock ModalBlock::build(const MassMoments& moments, const Eigen::VectorXd& extra) {
  ModalBlock b;
  b.m = static_cast<int>(moments.phi.size());
  const int m = b.m;
  if (extra.size() != 0 && extra.size() != m)
    throw NumericalError("ModalBlock::build: 'extra' has size " + std::to_string(extra.size()) + ", expected " +
                         std::to_string(m) + " or 0");
  Eigen::MatrixXd Pt = moments.phi_phi;
  if (extra.size() == m) Pt.diagonal() += extra;
  b.diag = Pt.diagonal();
  double min_diag = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {
    if (!(b.diag(i) > 0.0 && std::isfinite(b.diag(i))))
      throw NumericalError("ModalBlock::build: diagonal entry " + std::to_string(i) + " = " + std::to_string(b.diag(i)) +
                           " of the modal mass block, expected > 0");
    min_diag = std::min(min_diag, b.diag(i));
    for (int j = 0; j < m; ++j)
      if (j != i) b.max_offdiagonal = std::max(b.max_offdiagonal, std::abs(Pt(i, j)));
  }
  b.diagonal = b.max_offdiagonal <= kDiagonalTolerance * min_diag;
  b.diag_inv = b.diag.cwiseInverse();
  if (b.diagonal) {
    b.inv_a = b.diag_inv.cwiseProduct(moments.phi);
    b.inv_b = b.diag_inv.cwiseProduct(moments.x_phi);
  } else {
    const Eigen::LLT<Eigen::MatrixXd> llt(Pt);
    if (llt.info() != Eigen::Success)
      throw NumericalError("ModalBlock::build: the modal mass block is not positive definite");
    b.inverse = llt.solve(Eigen::MatrixXd::Identity(m, m));
    b.inverse = (0.5 * (b.inverse + b.inverse.transpose())).eval();
    b.inv_a = b.inverse * moments.phi;
    b.inv_b = b.inverse * moments.x_phi;
  }
  b.gaa = moments.phi.dot(b.inv_a);
  b.gab = moments.phi.dot(b.inv_b);
  b.gbb = moments.x_phi.dot(b.inv_b);
  return b;
}

Eigen::MatrixXd MagmasModel::stiffness_matrix() const {
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nq(), nq());
  for (int i = 0; i < m_; ++i) K(n_ + i, n_ + i) = k_diag_(i);
  return K;
}

Eigen::MatrixXd MagmasModel::damping_matrix() const {
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(nq(), nq());
  for (int i = 0; i < m_; ++i) D(n_ + i, n_ + i) = d_diag_(i);
  return D;
}

}  // namespace magmas

#pragma once
/// \file qp_ipopt.hpp
/// The QPs of the linear MPC (box_qp.hpp, dense_qp.hpp) solved by Ipopt
/// (interior point, MUMPS): the reference solver that solve_box_qp and
/// solve_dense_qp are tested against (tests/ocp/test_mpc_ipopt.cpp,
/// test_mpc_dense_qp.cpp, test_mpc_options.cpp) and timed against
/// (tests/ocp/bench_mpc.cpp). Part of magmas::ocp (it needs Ipopt); the QP
/// solvers themselves are in magmas::qp.
#include <Eigen/Core>

#include "magmas/qp/box_qp.hpp"
#include "magmas/qp/dense_qp.hpp"

namespace magmas::ocp {

/// The same box QP solved by Ipopt (interior point, MUMPS), the reference
/// solver: bounds as variable bounds, no constraints, dense lower
/// triangle of H as the constant Hessian (`hessian_constant`, `jac_c_constant`,
/// `jac_d_constant`), `tol` = `tolerance`, output silenced. z0 is the starting
/// point (Ipopt pushes it into the interior). Status kSolved only when Ipopt
/// reports Solve_Succeeded; `iterations` = Ipopt's iteration count.
BoxQpResult solve_box_qp_ipopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                               const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, double tolerance = 1e-10);

/// The same QP by Ipopt (interior point, MUMPS), the
/// reference solver: bounds as variable bounds, rows as constraints with the
/// constant sparse Jacobian A, the constant lower triangle of H as Hessian
/// (`jac_c_constant`, `jac_d_constant`, `hessian_constant`), `tol` = tolerance,
/// `bound_relax_factor` 0 (Ipopt's default relaxes every bound by 1e-8).
/// z0 is the starting point. Multipliers converted to the signs of DenseQpResult; `active`
/// = the constraints within 1e-9 (1 + |z|) of a finite bound.
DenseQpResult solve_dense_qp_ipopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                                   const Eigen::VectorXd& hi, const Eigen::MatrixXd& A, const Eigen::VectorXd& bl,
                                   const Eigen::VectorXd& bu, const Eigen::VectorXd& z0, double tolerance = 1e-10);

}  // namespace magmas::ocp

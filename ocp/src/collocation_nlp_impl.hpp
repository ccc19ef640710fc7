#pragma once
// The collocation NLP's data and evaluations (collocation_nlp_structure.hpp):
// the internal face shared by the structure, the Ipopt adapter
// (collocation_tnlp.hpp), the solve and the violation ranking. Not installed.
#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/collocation_nlp_structure.hpp"
#include "magmas/ocp/constraint_violation.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

struct CollocationNlpStructure::Impl {
  CollocationProblem pb;
  std::unique_ptr<PointFunction> fn;
  int nx = 0, nu = 0, nz = 0, nf = 0, P = 0, N = 0, nvar = 0, ncon = 0, iT = -1;
  double dt0 = 0.0;
  std::vector<double> beta;  // quadrature weight of point p, per unit h

  // One linear-plus-f block of nx defect rows: sum_lin a x_q + (T/N) sum_f c f(z_q).
  struct Defect {
    int row0 = 0;
    int interval = 0;
    const char* label = "defect";  // for diagnoses: "defect", "midpoint defect", "Simpson defect"
    std::vector<std::pair<int, double>> lin, fterm;
  };
  std::vector<Defect> defects;
  int pc_row0 = 0;
  std::vector<double> g_lo, g_hi, x_lo, x_hi;

  // Per-point structural patterns (probed at construction).
  std::vector<char> jpat, hpat;  // nf x nz, nz x nz (column-major)

  // Jacobian contributions: every nonzero of the constraint Jacobian has a slot
  // (its index in jrow/jcol, the pattern order); its value is the sum of the
  // entries below that name the slot.
  std::vector<int> jrow, jcol;
  /// A constant entry: v (the linear terms of the defects).
  struct JConst { int slot; double v; };
  /// The dynamics term of a defect row: (T/N) coef dF_out/dz_col at point `point`
  /// (F_out one component of f, z_col a variable of that point).
  struct DynamicsJacobianEntry { int slot, point, out, col; double coef; };
  /// The derivative of a defect row with respect to a free final time T:
  /// (1/N) coef F_out at point `point`.
  struct FinalTimeJacobianEntry { int slot, point, out; double coef; };
  /// A path (point-output) constraint row: dF_out/dz_col at point `point`.
  struct PathJacobianEntry { int slot, point, out, col; };
  std::vector<JConst> jconst;
  std::vector<DynamicsJacobianEntry> dynamics_jacobian_entries;
  std::vector<FinalTimeJacobianEntry> final_time_jacobian_entries;
  std::vector<PathJacobianEntry> path_jacobian_entries;

  // Hessian-of-the-Lagrangian contributions (lower triangle), slots into hrow/hcol as above.
  std::vector<int> hrow, hcol;
  /// Entry (i, j) of the Hessian of sum_o W_o F_o at point `point`, W the weights
  /// of its outputs in the Lagrangian (defect multipliers times (T/N) c, sigma
  /// times the running cost's quadrature weight, path-constraint multipliers).
  struct PointHessianEntry { int slot, point, i, j; };
  /// The cross derivative of a free final time T with variable j of point `point`.
  struct FinalTimeHessianEntry { int slot, point, j; };
  /// A constant entry (the smoothness and tracking terms), times sigma.
  struct ConstantHessianEntry { int slot; double v; };
  std::vector<PointHessianEntry> point_hessian_entries;
  std::vector<FinalTimeHessianEntry> final_time_hessian_entries;
  std::vector<ConstantHessianEntry> constant_hessian_entries;

  // Per-point caches.
  std::vector<double> F, J, H, W, WT;
  std::vector<double> x_val, x_jac;  // last evaluated decision vectors
  bool have_val = false, have_jac = false;

  int var(int p, int j) const { return p * nz + j; }
  double T(const double* w) const { return iT >= 0 ? w[iT] : pb.final_time; }

  Impl(const CollocationProblem& problem, const PointFunction& f);
  void build_quadrature();
  void build_constraints();
  void probe_patterns();
  int jslot(std::map<long long, int>& m, int r, int c);
  void build_jacobian();
  int hslot(std::map<long long, int>& m, int r, int c);
  void build_hessian();
  void build_bounds();

  // --- evaluations -------------------------------------------------------

  bool same(const std::vector<double>& cache, const double* w) const;

  void eval_values(const double* w);
  void eval_jacobians(const double* w);
  double Fp(int p, int o) const { return F[static_cast<size_t>(p) * nf + o]; }
  double Jp(int p, int o, int c) const { return J[static_cast<size_t>(p) * nf * nz + static_cast<size_t>(c) * nf + o]; }

  double objective(const double* w);

  // Tracking term (TrackingCost): adds its value to *obj and/or its gradient to grad.
  void tracking_terms(const double* w, double* obj, double* grad) const;

  void objective_gradient(const double* w, double* grad);
  void constraints(const double* w, double* g);
  void jacobian_values(const double* w, double* v);
  void hessian_values(const double* w, double sigma, const double* lambda, double* v);
  double max_defect(const double* w);
  double constraint_violation(const double* w);
  std::string state_name(int i) const;
  std::string control_name(int i) const;

  // Every violation of w above `threshold` (scaled), largest first, at most `count`.
  std::vector<ConstraintViolation> violations(const double* w, int count, double threshold);
  Eigen::VectorXd pack(const CollocationGuess& guess) const;
};

}  // namespace magmas::ocp

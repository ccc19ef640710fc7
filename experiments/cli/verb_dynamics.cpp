// `magmas dynamics`: every term of the MAGMaS equation of motion (paper eq. (10))
// at one state, for checking a model by hand or from a script.
//
// Convention (README "Conventions"): M(q) qddot + C(q, qdot) qdot + g(q) + K q + D qdot
// = B(q, theta_ar) u + f_ext. q = [theta (rad, n); delta (modal, m)]; theta_1 from
// the world x axis, theta_i (i > 1) relative to link i-1; gravity along -y.
// The robots' attitudes theta_ar default to the load angle theta_bar_l(q)
// (thrust perpendicular to the load, Sec. IV-B); --theta-ar sets them.
// With --u (n torques then k thrusts) the output also has qddot.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/model/magmas_model.hpp"

namespace magmas::cli {

namespace {

struct DynamicsOptions {
  SystemInput input;
  std::string q, qd, u, theta_ar;
  bool json = false;
};

void print_matrix(const char* name, const Eigen::MatrixXd& a) {
  std::printf("%s (%ldx%ld):\n", name, static_cast<long>(a.rows()), static_cast<long>(a.cols()));
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    std::printf("  ");
    for (Eigen::Index c = 0; c < a.cols(); ++c) std::printf(" %13.6g", a(r, c));
    std::printf("\n");
  }
}

void run_dynamics(const DynamicsOptions& o) {
  const std::string config_path = o.input.config_path();
  const SystemConfig cfg = o.input.read().system;
  const MagmasModel model = MagmasModel::build(cfg);
  const int nq = model.nq(), k = model.k();
  const Eigen::VectorXd q = o.q.empty() ? Eigen::VectorXd::Zero(nq) : parse_vector("--q", o.q, nq);
  const Eigen::VectorXd qd = o.qd.empty() ? Eigen::VectorXd::Zero(nq) : parse_vector("--qd", o.qd, nq);

  MagmasData<double> data(model);
  forward_kinematics<double>(model, data, q, qd);
  Eigen::VectorXd theta_ar = Eigen::VectorXd::Constant(k, data.theta_bar_l);
  if (!o.theta_ar.empty()) theta_ar = parse_vector("--theta-ar", o.theta_ar, k);

  compute_mass_matrix<double>(model, data, q);
  const Eigen::MatrixXd M = data.mass_matrix;
  compute_coriolis<double>(model, data, q, qd);
  const Eigen::MatrixXd C = data.coriolis_matrix;
  const Eigen::VectorXd Cqd = data.coriolis;
  compute_gravity<double>(model, data, q);
  const Eigen::VectorXd g = data.gravity;
  compute_input_matrix<double>(model, data, q, theta_ar);
  const Eigen::MatrixXd B = data.input_matrix;
  const Eigen::MatrixXd K = model.stiffness_matrix(), D = model.damping_matrix();
  const double T = kinetic_energy<double>(model, data, q, qd);
  const double Ug = potential_gravity<double>(model, data, q);
  const double Ue = potential_elastic(model, q);
  const Eigen::Vector3d xi = end_effector_pose<double>(model, data, q);
  const Eigen::Vector3d tip = load_tip_pose<double>(model, data, q);
  const double w_tip = tip_deflection(model, q);

  Eigen::VectorXd qdd;
  if (!o.u.empty()) {
    const Eigen::VectorXd u = parse_vector("--u", o.u, model.nu());
    forward_dynamics<double>(model, data, q, qd, u, theta_ar);
    qdd = data.qddot;
  }

  if (o.json) {
    json j;
    j["config"] = config_path;
    o.input.annotate(j);
    j["n"] = model.n();
    j["m"] = model.m();
    j["k"] = k;
    j["q"] = to_json(q);
    j["qdot"] = to_json(qd);
    j["theta_ar"] = to_json(theta_ar);
    j["mass_matrix"] = to_json(M);
    j["coriolis_matrix"] = to_json(C);
    j["coriolis"] = to_json(Cqd);
    j["gravity"] = to_json(g);
    j["stiffness"] = to_json(K);
    j["damping"] = to_json(D);
    j["input_matrix"] = to_json(B);
    j["kinetic_energy"] = T;
    j["potential_gravity"] = Ug;
    j["potential_elastic"] = Ue;
    j["end_effector_pose"] = to_json(xi);
    j["tip_position"] = {tip(0), tip(1)};
    j["tip_angle"] = tip(2);
    j["tip_deflection"] = w_tip;
    if (qdd.size() > 0) j["qddot"] = to_json(qdd);
    print_json(j);
    return;
  }
  print_load_note(o.input, cfg);
  std::printf("MAGMaS dynamics of %s (n = %d joints, m = %d modes, k = %d robots)\n", config_path.c_str(),
              model.n(), model.m(), k);
  std::printf("M qddot + C qdot + g + K q + D qdot = B u + f_ext   (SI; q = [theta rad; delta modal])\n");
  print_matrix("M(q)", M);
  print_matrix("C(q, qdot) (Christoffel)", C);
  print_matrix("C qdot", Cqd);
  print_matrix("g(q)", g);
  print_matrix("K", K);
  print_matrix("D", D);
  print_matrix("B(q, theta_ar)", B);
  std::printf("energies: kinetic %.9g J, gravity %.9g J, elastic %.9g J\n", T, Ug, Ue);
  std::printf("end-effector pose xi = (%.6g m, %.6g m, %.6g rad)\n", xi(0), xi(1), xi(2));
  std::printf("load tip (deflected) = (%.6g m, %.6g m), angle %.6g rad, deflection w(L) = %.6g m\n", tip(0),
              tip(1), tip(2), w_tip);
  if (qdd.size() > 0) print_matrix("qddot", qdd);
}

}  // namespace

void add_dynamics_verb(CLI::App& app) {
  auto o = std::make_shared<DynamicsOptions>();
  CLI::App* cmd = app.add_subcommand("dynamics", "Terms of the equation of motion (10) at one state: M, C, g, K, B, energies");
  add_system_options(cmd, o->input);
  cmd->add_option("--q", o->q, "q = theta (rad, n) then delta (m modal coordinates): v1,v2,... (default 0)")
      ->check(non_empty_list());
  cmd->add_option("--qd", o->qd, "qdot (n + m values, default 0)")->check(non_empty_list());
  cmd->add_option("--theta-ar", o->theta_ar, "Absolute robot attitudes, rad (k values; default: the load angle)")
      ->check(non_empty_list());
  cmd->add_option("--u", o->u, "Inputs: n joint torques (N m) then k thrusts (N); adds qddot to the output")
      ->check(non_empty_list());
  cmd->add_flag("--json", o->json, "Print one JSON object instead of tables");
  cmd->callback([o]() { run_dynamics(*o); });
}

}  // namespace magmas::cli

// Comparison study: the paper's rigid minimum-jerk reference vs the optimal
// plan, both tracked by the paper's controllers (plan_compare.hpp).
#include "studies/plan_compare.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "magmas/control/inverse_kinematics.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/actuator_limits.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/collocation_interpolation.hpp"
#include "studies/gnuplot.hpp"

namespace magmas::studies {

namespace {

/// The plan's end-effector reference (plan_compare.hpp, approach 2).
class PlanReference {
 public:
  PlanReference(const MagmasModel& model, const ocp::CollocationResult& plan, const ocp::PointFunction& f)
      : model_(model), plan_(plan), f_(f.clone()), data_(model), x_(plan.states.rows()), u_(plan.controls.rows()),
        z_(f.nz()), F_(f.nf()), J_(3, model.n()) {}

  control::PoseReference operator()(double t) {
    const int n = model_.n(), nq = model_.nq();
    const double tc = std::min(t, plan_.final_time);
    ocp::interpolate_state(plan_, tc, x_);
    ocp::interpolate_control(plan_, tc, u_);
    control::PoseReference r;
    const Eigen::VectorXd q = x_.head(nq), qd = x_.tail(nq);
    r.pose = end_effector_pose(model_, data_, ConstVectorRef<double>(q));
    if (t > plan_.final_time) return r;  // held at rest after T
    end_effector_jacobian(model_, data_, ConstVectorRef<double>(q), J_);
    const Eigen::VectorXd thd = qd.head(n);
    r.velocity = J_ * thd;
    z_ << x_, u_;
    f_->eval(z_.data(), F_.data());
    r.acceleration = J_ * F_.segment(nq, n) +
                     end_effector_jacobian_dot_times_qdot(model_, data_, ConstVectorRef<double>(q),
                                                          ConstVectorRef<double>(qd));
    return r;
  }

 private:
  const MagmasModel& model_;
  const ocp::CollocationResult& plan_;
  std::unique_ptr<ocp::PointFunction> f_;
  MagmasData<double> data_;
  Eigen::VectorXd x_, u_, z_, F_;
  Eigen::MatrixXd J_;
};

/// Approach 3 ("plan"): the paper's controller on the plan's end-effector
/// reference, with the plan's thrust fed forward and the LQR gain of (19)
/// acting on the deviation of the modal state from the plan's:
///     lambda = |f_plan(t)| - K_lqr [delta' - delta'_plan ; delta - delta_plan],
/// clamped to the robot's limits. This wrapper (written before the controller's
/// set_vibration_law hook existed) replaces its thrust AFTER compute() and
/// corrects its arm torque for the thrust actually applied: (12) cancels the
/// thrust's effect on the reduced arm dynamics, (B_t - M_td M_dd^-1 B_d) lambda,
/// computed with its own lambda, so tau -= (B_t - M_td M_dd^-1 B_d)(lambda - lambda_12).
/// The controller itself (and the paper's study) is unchanged.
class PlanThrustFeedforward final : public sim::Controller {
 public:
  PlanThrustFeedforward(const MagmasModel& model, control::PaperMagmasController& inner,
                        const ocp::CollocationResult& plan)
      : model_(model), inner_(inner), plan_(plan), data_(model), x_(plan.states.rows()), u_(plan.controls.rows()) {}
  void compute(double t, const sim::SimState& s, sim::Command& u) override {
    inner_.compute(t, s, u);
    const int n = model_.n(), m = model_.m(), k = model_.k(), nq = model_.nq();
    ocp::interpolate_state(plan_, t, x_);
    ocp::interpolate_control(plan_, t, u_);
    Eigen::VectorXd xt(2 * m);
    // interpolate_state holds the plan's final rest (qdot = 0) after T.
    xt << s.qdot.tail(m) - x_.segment(nq + n, m), s.q.tail(m) - x_.segment(n, m);
    const Eigen::VectorXd dl_lqr = -inner_.lqr_gain() * xt;
    compute_mass_matrix(model_, data_, ConstVectorRef<double>(s.q));
    const Eigen::MatrixXd M = data_.mass_matrix;
    compute_input_matrix(model_, data_, ConstVectorRef<double>(s.q), ConstVectorRef<double>(s.theta_ar));
    const Eigen::MatrixXd& B = data_.input_matrix;
    const Eigen::MatrixXd Bt = B.block(0, n, n, k), Bd = B.block(n, n, m, k);
    const Eigen::MatrixXd arm = Bt - M.block(0, n, n, m) * M.block(n, n, m, m).llt().solve(Bd);
    Eigen::VectorXd delta(k);
    for (int j = 0; j < k; ++j) {
      const double lam = saturate_input(model_, n + j, u_.segment(n + 2 * j, 2).norm() + dl_lqr(j));
      delta(j) = lam - u.thrust(j);
      u.thrust(j) = lam;
    }
    u.tau -= arm * delta;
  }

 private:
  const MagmasModel& model_;
  control::PaperMagmasController& inner_;
  const ocp::CollocationResult& plan_;
  MagmasData<double> data_;
  Eigen::VectorXd x_, u_;
};

/// Records the traces and the effort of the applied inputs at each controller tick.
class ApproachObserver final : public sim::Observer {
 public:
  ApproachObserver(const MagmasModel& model, ApproachRun& run, double T, double h)
      : model_(model), run_(run), data_(model), T_(T), h_(h) {
    run_.peak_thrust_per_robot.assign(static_cast<std::size_t>(model.k()), 0.0);
  }
  void on_tick(double t, const sim::SimState& s, const sim::Command&, const sim::Command& applied) override {
    const double w = tip_deflection(model_, s.q);
    const Eigen::Vector2d tip = load_point_position(model_, data_, s.q, model_.load_length());
    run_.t.push_back(t);
    run_.w_tip.push_back(w);
    run_.tip_x.push_back(tip.x());
    run_.tip_y.push_back(tip.y());
    for (int i = 0; i < applied.tau.size(); ++i) {
      const double tau = applied.tau(i);
      run_.torque_effort += tau * tau * h_;
    }
    for (int j = 0; j < applied.thrust.size(); ++j) {
      const double lambda = applied.thrust(j);
      run_.thrust_effort += lambda * lambda * h_;
      run_.peak_thrust = std::max(run_.peak_thrust, lambda);
      run_.peak_thrust_per_robot[static_cast<std::size_t>(j)] = std::max(run_.peak_thrust_per_robot[static_cast<std::size_t>(j)], lambda);
    }
    if (t <= T_ + 1e-12) run_.motion_peak_tip_deflection = std::max(run_.motion_peak_tip_deflection, std::abs(w));
  }

 private:
  const MagmasModel& model_;
  ApproachRun& run_;
  MagmasData<double> data_;
  double T_, h_;
};

/// thrust_plan: feed the plan's thrust forward (PlanThrustFeedforward), else (15) + (19).
ApproachRun run_approach(const MagmasModel& model, const std::string& name,
                         control::PaperMagmasController::Reference reference, const sim::SimState& x0, double T,
                         const Eigen::Vector2d& target, const PlanCompareOptions& o,
                         const ocp::CollocationResult* thrust_plan = nullptr) {
  ApproachRun run;
  run.name = name;
  control::PaperMagmasController ctrl(model, o.gains, control::PaperController::kProposed, std::move(reference));
  std::unique_ptr<PlanThrustFeedforward> ff;
  if (thrust_plan != nullptr) ff = std::make_unique<PlanThrustFeedforward>(model, ctrl, *thrust_plan);
  ApproachObserver observer(model, run, T, 1.0 / o.control_rate);
  sim::SimulationOptions so;
  so.duration = T + o.settle_time;
  so.dt = o.dt;
  so.control_rate = o.control_rate;
  sim::Simulator simulator(model, so);
  const sim::SimulationResult res =
      simulator.run(x0, ff ? static_cast<sim::Controller&>(*ff) : static_cast<sim::Controller&>(ctrl), &observer);
  run.status = res.ok() ? "success" : std::string(sim::to_string(res.status)) + ": " + res.message;
  double ss = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    if (run.t[i] < T - 1e-12) continue;
    ss += run.w_tip[i] * run.w_tip[i];
    ++count;
    run.residual_peak_tip_deflection = std::max(run.residual_peak_tip_deflection, std::abs(run.w_tip[i]));
  }
  run.residual_rms_tip_deflection = count ? std::sqrt(ss / count) : 0.0;
  MagmasData<double> d(model);
  const Eigen::Vector2d tip = load_point_position(model, d, res.final_state.q, model.load_length());
  run.final_tip_error = (tip - target).norm();
  return run;
}

void write_outputs(const PlanCompareResult& r, const PlanCompareOptions& o, std::vector<std::string>& files,
                   std::string& note) {
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) throw InputError("plan compare: cannot create the output directory '" + o.out_dir + "': " + ec.message());
  for (const ApproachRun* a : {&r.paper, &r.reference_only, &r.optimal}) {
    std::ostringstream dat;
    dat << "# t (s)  w(L) (mm)  tip x (m)  tip y (m)  [" << a->name << "]\n";
    for (std::size_t i = 0; i < a->t.size(); ++i)
      dat << a->t[i] << ' ' << 1e3 * a->w_tip[i] << ' ' << a->tip_x[i] << ' ' << a->tip_y[i] << '\n';
    const std::string path = o.out_dir + "/compare_" + a->name + ".dat";
    write_file_atomic(path, dat.str());
    files.push_back(path);
  }
  const std::string md = o.out_dir + "/summary.md", js = o.out_dir + "/compare.json";
  write_file_atomic(md, plan_compare_markdown(r, o));
  write_file_atomic(js, plan_compare_json(r, o));
  files.push_back(md);
  files.push_back(js);
  if (!o.figures) return;
  if (!gnuplot_available()) {
    note = "compare.png skipped: gnuplot is not on PATH";
    return;
  }
  std::ostringstream gp;
  const std::string& d = o.out_dir;
  gp << "set terminal pngcairo size 1200,900 font 'Sans,11'\nset output '@OUT@'\n"
     << "set multiplot layout 2,1 title 'Rest-to-rest manoeuvre: paper (min-jerk + (12) + (19)) vs optimal plan'\n"
     << "set grid\nset key top right\n"
     << "set title 'Load-tip deflection w(L)'\nset xlabel 't (s)'\nset ylabel 'w(L) (mm)'\n"
     << "set arrow from " << r.final_time << ", graph 0 to " << r.final_time << ", graph 1 nohead dt 2 lc rgb 'gray'\n"
     << "plot '" << d << "/compare_paper.dat' u 1:2 w l lw 1.5 lc rgb '#d62728' t 'paper: min-jerk rigid reference', \\\n"
     << "     '" << d << "/compare_plan-reference.dat' u 1:2 w l lw 1.5 lc rgb '#1f77b4' t 'plan reference only', \\\n"
     << "     '" << d << "/compare_plan.dat' u 1:2 w l lw 2 lc rgb '#2ca02c' t 'plan reference + plan thrust'\n"
     << "unset arrow\nset title 'Load-tip path'\nset xlabel 'x (m)'\nset ylabel 'y (m)'\nset size ratio -1\n"
     << "plot '" << d << "/compare_paper.dat' u 3:4 w l lw 1.5 lc rgb '#d62728' t 'paper', \\\n"
     << "     '" << d << "/compare_plan-reference.dat' u 3:4 w l lw 1.5 lc rgb '#1f77b4' t 'plan reference only', \\\n"
     << "     '" << d << "/compare_plan.dat' u 3:4 w l lw 2 lc rgb '#2ca02c' t 'plan reference + plan thrust'\n"
     << "unset multiplot\n";
  const std::string png = o.out_dir + "/compare.png";
  render_png(png, gp.str());
  files.push_back(png);
}

std::string mm(double v) { return format_number(1e3 * v, 3); }
/// "a / b / c" (N, 4 significant digits), one value per robot.
std::string per_robot(const std::vector<double>& v) {
  std::string s;
  for (std::size_t j = 0; j < v.size(); ++j) s += (j ? " / " : "") + format_number(v[j], 4);
  return s.empty() ? "-" : s;
}

}  // namespace

ValidationError PlanCompareOptions::validate() const {
  if (!(settle_time > 0.0) || !(dt > 0.0) || !(control_rate > 0.0))
    return "plan compare: settle_time, dt and control_rate must be > 0 (got " + format_number(settle_time) + " s, " +
           format_number(dt) + " s, " + format_number(control_rate) + " Hz)";
  return std::nullopt;
}

ValidationError plan_compare_support(const MagmasModel& model) {
  const int n = model.n(), m = model.m(), k = model.k();
  const std::string sizes = " (the system has n = " + std::to_string(n) + ", m = " + std::to_string(m) +
                            ", k = " + std::to_string(k) + ")";
  if (n < 3)
    return "plan compare: the paper's workspace control (12) tracks the end effector's pose (x, y, angle), "
           "which an arm of n < 3 joints cannot follow; --compare needs n >= 3" + sizes;
  if (m < 1)
    return "plan compare: the paper's vibration suppression (19) acts on the load's modes; a rigid load "
           "(load.modes = 0) has none, --compare needs m >= 1" + sizes;
  if (k < 1)
    return "plan compare: the paper's feedforward (15) and vibration suppression (19) act through the aerial "
           "robots' thrust; --compare needs k >= 1 aerial robot" + sizes;
  return std::nullopt;
}

PlanCompareResult run_plan_compare(const SystemConfig& config, const ocp::PlanTask& task,
                                   const PlanCompareOptions& o, const ocp::PlanReport* solved) {
  require_valid(o.validate());
  const MagmasModel model = MagmasModel::build(config);
  require_valid(plan_compare_support(model));
  const int n = model.n(), k = model.k();
  auto say = [&](const std::string& s) {
    if (o.progress) o.progress(s);
  };
  PlanCompareResult r;
  r.final_time = task.grid.final_time;
  const ocp::TranscribedTask tt = ocp::transcribe(model, task);
  if (solved != nullptr) {
    r.plan = *solved;
  } else {
    say("plan compare: solving the optimal plan (N = " + std::to_string(task.grid.intervals) + ")");
    r.plan = ocp::plan(model, task);
  }
  if (!r.plan.solution.success)
    throw InputError("plan compare: task " + task.source + " has no optimal plan: " + r.plan.diagnosis);
  const double T = r.plan.solution.final_time;
  r.final_time = T;

  // Common initial state: the task's static equilibrium (15), at rest.
  sim::SimState x0 = sim::SimState::zero(model);
  x0.q = tt.initial.q;
  x0.qdot.setZero();
  for (int j = 0; j < k; ++j) x0.theta_ar(j) = std::atan2(-tt.initial.u(n + 2 * j), tt.initial.u(n + 2 * j + 1));

  // 1) The paper's way: rigid-load minimum-jerk tip path.
  const Eigen::Vector3d rigid0 = control::rigid_task_point(model, x0.q.head(n), model.load_length());
  const Eigen::Vector3d tip1(task.target_tip(0), task.target_tip(1),
                             task.target_tip_angle ? *task.target_tip_angle : rigid0(2));
  const control::MinimumJerkTrajectory path(rigid0, tip1, T);
  say("plan compare: simulating the paper's way (minimum-jerk rigid reference, (12) + (19))");
  r.paper = run_approach(
      model, "paper", [&](double t) { return control::end_effector_from_rigid_tip(model, path(t)); }, x0, T,
      task.target_tip, o);

  // 2) The optimal plan's end-effector trajectory, same controllers.
  auto ref = std::make_shared<PlanReference>(model, r.plan.solution, *tt.point_function);
  say("plan compare: simulating the optimal plan's reference tracked by (12) + (15) + (19)");
  r.reference_only =
      run_approach(model, "plan-reference", [ref](double t) { return (*ref)(t); }, x0, T, task.target_tip, o);
  say("plan compare: simulating the optimal plan tracked by (12), its thrust fed forward, (19) on the deviation");
  r.optimal = run_approach(model, "plan", [ref](double t) { return (*ref)(t); }, x0, T, task.target_tip, o,
                           &r.plan.solution);

  if (!o.out_dir.empty()) write_outputs(r, o, r.files, r.figure_note);
  return r;
}

std::string plan_compare_markdown(const PlanCompareResult& r, const PlanCompareOptions& o) {
  std::ostringstream md;
  md << "# Rest-to-rest manoeuvre: the paper's way vs the optimal plan\n\n"
     << "Both runs: the paper's proposed controllers, workspace control (12) + LQR vibration suppression (19) "
        "around the feedforward (15), same gains, RK4 at dt = "
     << format_number(o.dt) << " s, controllers at " << format_number(o.control_rate) << " Hz, from the task's "
     << "static equilibrium, for T + " << format_number(o.settle_time) << " s (T = " << format_number(r.final_time)
     << " s).\n\n"
     << "- **paper**: reference = rigid-load minimum-jerk tip path mapped to the end effector.\n"
     << "- **plan-reference**: reference = end-effector trajectory of the optimal plan (flexible dynamics, Ipopt: "
     << r.plan.solution.iterations << " iterations, objective " << format_number(r.plan.solution.objective, 6)
     << "); thrust from the controller's own (15) + (19).\n"
     << "- **plan**: the same reference, the plan's thrust fed forward, the LQR gain of (19) on the deviation of "
        "the modal state from the plan's; the arm torque of (12) corrected for the thrust applied.\n\n"
     << "| approach | residual RMS w(L) (mm) | residual peak w(L) (mm) | peak w(L) in motion (mm) | peak thrust (N)"
     << (r.paper.peak_thrust_per_robot.size() > 1 ? " per robot" : "")
     << " | int tau^2 dt (N^2 m^2 s) | int lambda^2 dt (N^2 s) | final tip error (mm) | simulator |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const ApproachRun* a : {&r.paper, &r.reference_only, &r.optimal})
    md << "| " << a->name << " | " << mm(a->residual_rms_tip_deflection) << " | "
       << mm(a->residual_peak_tip_deflection) << " | " << mm(a->motion_peak_tip_deflection) << " | "
       << per_robot(a->peak_thrust_per_robot) << " | " << format_number(a->torque_effort, 5) << " | "
       << format_number(a->thrust_effort, 5) << " | " << mm(a->final_tip_error) << " | " << a->status << " |\n";
  const double ratio = r.optimal.residual_rms_tip_deflection > 0
                           ? r.paper.residual_rms_tip_deflection / r.optimal.residual_rms_tip_deflection
                           : 0.0;
  md << "\nResidual vibration = w(L) over [T, T + " << format_number(o.settle_time)
     << " s] (its static value under (15) is 0). The plan's residual RMS is " << format_number(ratio, 3)
     << "x smaller than the paper's way.\n\nFigure: `compare.png` (tip deflection over time, tip paths).\n";
  return md.str();
}

std::string plan_compare_json(const PlanCompareResult& r, const PlanCompareOptions& o) {
  using nlohmann::json;
  json j;
  j["final_time_s"] = r.final_time;
  j["settle_time_s"] = o.settle_time;
  j["plan"] = {{"status", r.plan.solution.status},
               {"iterations", r.plan.solution.iterations},
               {"objective", r.plan.solution.objective},
               {"solve_time_s", r.plan.solution.solve_time_s}};
  for (const ApproachRun* a : {&r.paper, &r.reference_only, &r.optimal})
    j["runs"][a->name] = {{"status", a->status},
                          {"residual_rms_tip_deflection_m", a->residual_rms_tip_deflection},
                          {"residual_peak_tip_deflection_m", a->residual_peak_tip_deflection},
                          {"motion_peak_tip_deflection_m", a->motion_peak_tip_deflection},
                          {"peak_thrust_n", a->peak_thrust},
                          {"peak_thrust_per_robot_n", a->peak_thrust_per_robot},
                          {"torque_effort_n2m2s", a->torque_effort},
                          {"thrust_effort_n2s", a->thrust_effort},
                          {"final_tip_error_m", a->final_tip_error}};
  j["files"] = r.files;
  return j.dump(2) + "\n";
}

}  // namespace magmas::studies

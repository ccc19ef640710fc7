// `magmas simulate`: free or constant-input response of a MAGMaS (paper
// Sec. III eq. (10)), simulated by magmas::sim::Simulator.
//
// Steps: 1. read the system (--config, default experiments/configs/paper.yaml);
// 2. initial state from --q0/--qd0 (default: all zero; the arm then stretches
// along the world x axis and falls under gravity); the aerial robots' attitude
// starts at the load angle theta_bar_l(q0) (thrust perpendicular to the load,
// the paper's choice cos(theta_ar^L) = 1, Sec. IV-B) and is held (zero
// attitude rate); 3. constant inputs --tau (n, N m) and --thrust (k, N), held
// by a zero-order hold at --rate Hz and saturated at the config's limits;
// 4. output: DIR/simulation.csv (columns: magmas/sim/simulator.hpp) and a
// summary on stdout (human, or one JSON object with --json). Progress goes to
// stderr for runs of 5 s or more. A run that stops (NaN, blow-up) or whose
// energy balance says it is inaccurate prints its summary, keeps the log, and
// exits with code 1. An RK4 step too long for the system's highest frequency is
// substepped, and the note says so (magmas/sim/simulator.hpp).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/simulator.hpp"
#include "studies/output_folder.hpp"

namespace magmas::cli {

namespace {

struct SimulateOptions {
  SystemInput input;
  /// duration, dt and log_rate bound to the flags; the integrator, rates, log path and
  /// progress set from the other flags.
  sim::SimulationOptions sim;
  std::string integrator = "rk4";
  double rate = 0.0;  ///< Hz; not given (0): one tick per dt (RK4) or 1 kHz (adaptive): the input is constant
  double rtol = 1e-9;
  std::string q0, qd0, tau, thrust;
  std::string out = "results/simulate";
  bool json = false;
};

json energies_json(const sim::Energies& e) {
  return {{"kinetic", e.kinetic}, {"gravity", e.gravity}, {"elastic", e.elastic}, {"total", e.total()}};
}

void run_simulate(const SimulateOptions& o) {
  // 1. System.
  const std::string config_path = o.input.config_path();
  const SystemConfig cfg = o.input.read().system;
  const MagmasModel model = MagmasModel::build(cfg);
  const int n = model.n(), nq = model.nq(), k = model.k();

  // 2. Initial state.
  sim::SimState s0 = sim::SimState::zero(model);
  if (!o.q0.empty()) s0.q = parse_vector("--q0", o.q0, nq);
  if (!o.qd0.empty()) s0.qdot = parse_vector("--qd0", o.qd0, nq);
  {
    MagmasData<double> data(model);
    forward_kinematics<double>(model, data, s0.q);
    s0.theta_ar.setConstant(data.theta_bar_l);
  }

  // 3. Inputs and options.
  sim::Command u = sim::Command::zero(model);
  if (!o.tau.empty()) u.tau = parse_vector("--tau", o.tau, n);
  if (!o.thrust.empty()) {
    if (k == 0) throw InputError("--thrust: the system in " + config_path + " has no aerial robots");
    u.thrust = parse_vector("--thrust", o.thrust, k);
  }
  sim::SimulationOptions so = o.sim;
  if (o.integrator == "rk4") {
    so.integrator = sim::IntegratorKind::kRk4;
  } else if (o.integrator == "adaptive") {
    so.integrator = sim::IntegratorKind::kAdaptive;
    so.adaptive.rtol = o.rtol;
    so.adaptive.atol = o.rtol * 1e-2;
  } else {
    throw InputError("--integrator: expected rk4 or adaptive, found '" + o.integrator + "'");
  }
  // A constant input needs no ticks of its own: by default they fall on the RK4 steps, so
  // that they do not shorten them (a 1 kHz default made --dt above 1 ms a silent no-op).
  so.control_rate = o.rate > 0.0 ? o.rate : (o.integrator == "rk4" ? 1.0 / so.dt : 1000.0);
  // Flags become SimulationOptions fields; name the flag in the message.
  if (const ValidationError e = so.validate(model))
    throw InputError(std::string("--duration/--dt/--rate/--log-rate/--rtol: ") + *e);
  const WorkEstimate work =
      simulation_work(model, {1.0, so.duration, so.dt, so.control_rate, so.log_rate,
                              so.integrator == sim::IntegratorKind::kRk4, so.max_step_omega, 0.0});
  require_within_limits("simulate", work, o.input.force);  // before any file is written
  studies::OutputFolder folder(o.out, "simulate");  // all or nothing (studies/output_folder.hpp)
  so.log_path = folder.staging() + "/simulation.csv";
  if (so.duration >= 5.0 || work.seconds > kProgressSeconds) {
    so.progress_interval = so.duration / 10.0;
    so.progress = [d = so.duration](double t) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "t = %.3g / %.3g s", t, d);
      progress("simulate", buf);
    };
  }
  sim::Simulator simulator(model, so);
  sim::ConstantInput controller(u);
  const sim::SimulationResult r = simulator.run(s0, controller);
  folder.publish();
  so.log_path = folder.final_path(so.log_path);

  // 4. Summary.
  const double drift = r.energy_residual;
  if (!r.note.empty()) progress("simulate", r.note);
  if (o.json) {
    json j;
    j["config"] = config_path;
    o.input.annotate(j);
    j["status"] = sim::to_string(r.status);
    j["message"] = r.message;
    j["integrator"] = o.integrator;
    j["duration"] = so.duration;
    j["dt"] = so.dt;
    j["step"] = r.step;  // RK4 step used (dt / substeps)
    j["substeps"] = r.substeps;
    j["max_step_taken"] = r.max_step_taken;
    j["omega_max"] = r.omega_max;
    j["note"] = r.note;
    j["control_rate"] = so.control_rate;
    j["t_final"] = r.final_state.t;
    j["q"] = to_json(r.final_state.q);
    j["qdot"] = to_json(r.final_state.qdot);
    j["theta_ar"] = to_json(r.final_state.theta_ar);
    j["energy_initial"] = energies_json(r.initial_energy);
    j["energy_final"] = energies_json(r.final_energy);
    j["work_in"] = r.work_in;
    j["work_damping"] = r.work_damping;
    j["energy_balance_error"] = drift;
    j["energy_scale"] = r.energy_scale;
    j["relative_energy_balance_error"] = r.relative_energy_residual();
    j["saturation"] = {{"torque_ticks", r.saturation.torque_ticks},
                       {"torque_time", r.saturation.torque_time},
                       {"thrust_ticks", r.saturation.thrust_ticks},
                       {"thrust_time", r.saturation.thrust_time}};
    j["steps"] = r.steps;
    j["rejected_steps"] = r.rejected_steps;
    j["evaluations"] = r.evaluations;
    j["controller_ticks"] = r.controller_ticks;
    j["log"] = so.log_path;
    j["log_rows"] = r.log_rows;
    j["wall_time"] = r.wall_time;
    print_json(j);
  } else {
    print_load_note(o.input, cfg);
    std::printf("Simulation of %s: %s, %g s, %s", config_path.c_str(), sim::to_string(r.status), so.duration,
                o.integrator.c_str());
    if (o.integrator == "rk4")
      std::printf(" (dt = %g s, steps of %g s, longest taken %g s; omega_max = %g rad/s)", so.dt, r.step,
                  r.max_step_taken, r.omega_max);
    std::printf(", input held at %g Hz\n", so.control_rate);
    if (!r.note.empty()) std::printf("note: %s\n", r.note.c_str());
    if (!r.ok())
      std::printf("%s: %s\n", r.status == sim::SimulationStatus::kInaccurate ? "NOT ACCURATE" : "stopped",
                  r.message.c_str());
    std::printf("final time %.6g s\n", r.final_state.t);
    auto row = [](const char* name, const Eigen::VectorXd& v) {
      std::printf("  %-9s", name);
      for (Eigen::Index i = 0; i < v.size(); ++i) std::printf(" %12.6g", v[i]);
      std::printf("\n");
    };
    row("q", r.final_state.q);
    row("qdot", r.final_state.qdot);
    row("theta_ar", r.final_state.theta_ar);
    std::printf("energy (J)     kinetic      gravity      elastic        total\n");
    const auto& a = r.initial_energy;
    const auto& b = r.final_energy;
    std::printf("  initial %12.6g %12.6g %12.6g %12.6g\n", a.kinetic, a.gravity, a.elastic, a.total());
    std::printf("  final   %12.6g %12.6g %12.6g %12.6g\n", b.kinetic, b.gravity, b.elastic, b.total());
    std::printf("work of inputs %.6g J, dissipated %.6g J, energy balance error %.3g J (%.3g of the energy scale "
                "%.4g J)\n", r.work_in, r.work_damping, drift, r.relative_energy_residual(), r.energy_scale);
    for (int i = 0; i < n; ++i)
      if (r.saturation.torque_ticks[i] > 0)
        std::printf("torque %d saturated %ld ticks (%.4g s)\n", i + 1, r.saturation.torque_ticks[i],
                    r.saturation.torque_time[i]);
    for (int i = 0; i < k; ++i)
      if (r.saturation.thrust_ticks[i] > 0)
        std::printf("thrust %d saturated %ld ticks (%.4g s)\n", i + 1, r.saturation.thrust_ticks[i],
                    r.saturation.thrust_time[i]);
    std::printf("%ld steps (%ld rejected), %ld evaluations, %ld controller ticks, %.3g s wall\n", r.steps,
                r.rejected_steps, r.evaluations, r.controller_ticks, r.wall_time);
    std::printf("log: %s (%ld rows)\n", so.log_path.c_str(), r.log_rows);
  }
  if (!r.ok())
    throw std::runtime_error(std::string(r.status == sim::SimulationStatus::kInaccurate ? "simulation inaccurate: "
                                                                                         : "simulation stopped: ") +
                             r.message);
}

}  // namespace

void add_simulate_verb(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", "Free or constant-input response of the MAGMaS (eq. (10))");
  add_system_options(cmd, o->input);
  cmd->add_option("--duration", o->sim.duration, "Simulated time, s")->capture_default_str()->check(positive_number("s"));
  cmd->add_option("--dt", o->sim.dt, "RK4 step, s")->capture_default_str()->check(positive_number("s"));
  cmd->add_option("--integrator", o->integrator, "rk4 (fixed step) or adaptive (Dormand-Prince 5(4))");
  cmd->add_option("--rate", o->rate,
                  "Input (zero-order hold) rate, Hz (default: one tick per --dt for rk4, 1000 for adaptive)")
      ->check(positive_number("Hz"));
  cmd->add_option("--log-rate", o->sim.log_rate, "CSV rows per second, Hz")->capture_default_str()
      ->check(positive_number("Hz"));
  cmd->add_option("--rtol", o->rtol, "Relative tolerance of the adaptive integrator (atol = rtol / 100)")
      ->capture_default_str()->check(number_in({0.0, 0.1, true, false, ""}));
  cmd->add_option("--q0", o->q0, "Initial q = theta (rad, n) then delta (m modal coordinates): v1,v2,...")
      ->check(non_empty_list());
  cmd->add_option("--qd0", o->qd0, "Initial qdot (n + m values)")->check(non_empty_list());
  cmd->add_option("--tau", o->tau, "Constant joint torques, N m (n values; default 0)")->check(non_empty_list());
  cmd->add_option("--thrust", o->thrust, "Constant thrusts, N (one per aerial robot; default 0)")
      ->check(non_empty_list());
  cmd->add_option("--out", o->out, "Output directory for simulation.csv (default results/simulate)");
  cmd->add_flag("--json", o->json, "Print one JSON object instead of a table");
  cmd->callback([o]() { run_simulate(*o); });
}

}  // namespace magmas::cli

// `magmas controllability`: controllability of the linearised deflection dynamics (paper Sec. IV-B,
// eq. (16), Lemma 1, Theorem 1; docs/paper-corrections.md C11-C13). See magmas/control/controllability.hpp for every measure.
//
// --position moves aerial robot 1 (the first in the config, sorted by position) and rebuilds the modal
// model with its mass there; --theta-ar-rel applies to every robot. --sweep varies robot 1 over
// --sweep-positions points in (0, L] and --sweep-angles angles in [-pi/2, pi/2]. --out DIR writes
// DIR/controllability.json (and DIR/controllability_sweep.csv with --sweep) atomically.
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/control/controllability.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/system_file.hpp"
#include "studies/output_folder.hpp"

namespace magmas::cli {

namespace {

struct ControllabilityCliOptions {
  SystemInput input;
  double position = std::numeric_limits<double>::quiet_NaN();
  double theta = 0.0;
  control::ControllabilityOptions analysis;  ///< --horizon bound to analysis.horizon
  bool sweep = false;
  int sweep_positions = 50, sweep_angles = 37;
  bool json = false;
  std::string out;
};

// common.hpp's to_json overloads (Ref<VectorXd> / Ref<MatrixXd>) are ambiguous for a plain
// Eigen object; these pick one explicitly.
json vec_json(const Eigen::VectorXd& v) { return to_json(Eigen::Ref<const Eigen::VectorXd>(v)); }
json mat_json(const Eigen::MatrixXd& m) { return to_json(Eigen::Ref<const Eigen::MatrixXd>(m)); }

json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json condition_json(const control::TheoremCondition& c) { return {{"satisfied", c.satisfied}, {"value", c.value}}; }

json report_json(const control::ControllabilityReport& r, const SystemConfig& c, double theta) {
  json j;
  j["source"] = c.source;
  j["modes"] = r.modes;
  j["inputs"] = r.inputs;
  j["positions"] = json::array();
  for (const auto& a : c.aerial_robots) j["positions"].push_back(a.position);
  j["theta_ar_rel"] = theta;
  j["rank"] = r.rank;
  j["state_dimension"] = 2 * r.modes;
  j["controllable"] = r.controllable;
  j["rank_method"] = "SLICOT staircase (AB01ND) in energy coordinates";
  j["rank_threshold"] = r.rank_threshold;
  j["uncontrollable_dimension"] = r.uncontrollable_dimension;
  j["singular_values"] = vec_json(r.singular_values);
  j["condition_number"] = finite_or_null(r.condition_number);  // null: singular (infinite)
  j["det_Cs"] = finite_or_null(r.det_Cs(0));  // robot 1; null: overflows a double (many modes)
  j["det_Cs_vandermonde"] = finite_or_null(r.det_Cs_vandermonde(0));
  j["det_Cs_per_robot"] = vec_json(r.det_Cs);
  j["det_Cs_vandermonde_per_robot"] = vec_json(r.det_Cs_vandermonde);
  j["conditions"] = {{"design", condition_json(r.design)},
                     {"control", condition_json(r.control)},
                     {"physical", condition_json(r.physical)}};
  j["horizon"] = r.horizon;
  j["gramian_min_eig"] = r.gramian_min_eig;
  j["gramian_max_eig"] = r.gramian_max_eig;
  j["gramian_energy_min_eig"] = r.gramian_energy_min_eig;
  j["gramian_energy_reference_max_eig"] = r.gramian_reference_max_eig;
  j["gramian_positive_definite"] = r.gramian_positive_definite;
  j["F"] = mat_json(r.dynamics.F);
  j["G"] = mat_json(r.dynamics.G);
  return j;
}

void run_controllability(const ControllabilityCliOptions& o) {
  SystemConfig c = o.input.read().system;
  if (c.k() == 0)
    throw InputError(c.source + ": key `aerial_robots`: expected at least one aerial robot for the analysis");
  if (!std::isnan(o.position)) {
    if (!(o.position > 0.0 && o.position <= c.load.length))
      throw InputError("--position: " + std::to_string(o.position) + " m, expected a position in (0, load.length = " +
                       std::to_string(c.load.length) + "] m");
    c.aerial_robots[0].position = o.position;
    require_valid(c.validate());  // e.g. two robots at one position
  }
  if (c.m() < 1) throw InputError(c.source + ": key `load.modes`: expected at least 1 mode for the analysis");
  const control::ControllabilityOptions& opt = o.analysis;
  if (o.sweep) {
    // Each grid point rebuilds the modal model and runs the analysis: timed here on one point.
    const double points = static_cast<double>(o.sweep_positions) * o.sweep_angles;
    const double point_s = time_call([&] { (void)control::analyse_controllability(c, {o.theta}, opt); });
    WorkEstimate work;
    work.flags = "--sweep-positions/--sweep-angles";
    work.what = format_number(points, 3) + " grid points (" + std::to_string(o.sweep_positions) + " x " +
                std::to_string(o.sweep_angles) + ")";
    work.count = points;
    work.seconds = points * point_s;
    // 7 result matrices of doubles, the JSON copy (~25 bytes a number) and the CSV (~120 bytes a row).
    work.memory_bytes = points * (7 * 8.0 + 7 * 25.0 * 2);
    work.disk_bytes = o.out.empty() ? 0.0 : points * (120.0 + 7 * 25.0);
    require_within_limits("controllability", work, o.input.force);
  }
  studies::OutputFolder folder(o.out, "controllability");  // all or nothing (studies/output_folder.hpp)
  const auto rep = control::analyse_controllability(c, {o.theta}, opt);
  json j = report_json(rep, c, o.theta);
  o.input.annotate(j);

  control::ControllabilitySweep sw;
  if (o.sweep) {
    Eigen::VectorXd xs(o.sweep_positions), th(o.sweep_angles);
    for (int p = 0; p < o.sweep_positions; ++p) xs(p) = c.load.length * (p + 1) / o.sweep_positions;
    for (int t = 0; t < o.sweep_angles; ++t)
      th(t) = o.sweep_angles == 1 ? 0.0 : -std::numbers::pi / 2 + std::numbers::pi * t / (o.sweep_angles - 1);
    progress("controllability", "sweep over " + std::to_string(xs.size()) + " positions x " +
                                    std::to_string(th.size()) + " angles");
    auto moving = c;
    sw = control::sweep_controllability(moving, 0, xs, th, opt);
    j["sweep"] = {{"robot", 0},
                  {"positions", vec_json(sw.positions)},
                  {"thetas", vec_json(sw.thetas)},
                  {"rank", mat_json(Eigen::MatrixXd(sw.rank.cast<double>()))},
                  {"gramian_min_eig", mat_json(sw.gramian_min_eig)},
                  {"det_Cs", mat_json(sw.det_Cs)},
                  {"design_value", mat_json(sw.design_value)}};
  }

  if (!o.out.empty()) {
    write_file_atomic(folder.staging() + "/controllability.json", j.dump(2) + "\n");
    if (o.sweep) {
      AtomicFile f(folder.staging() + "/controllability_sweep.csv");
      f << "position_m,theta_ar_rel_rad,rank,gramian_min_eig,det_Cs,design_value,condition_number\n";
      f.stream().precision(12);
      for (Eigen::Index p = 0; p < sw.positions.size(); ++p)
        for (Eigen::Index t = 0; t < sw.thetas.size(); ++t)
          f << sw.positions(p) << ',' << sw.thetas(t) << ',' << sw.rank(p, t) << ',' << sw.gramian_min_eig(p, t)
            << ',' << sw.det_Cs(p, t) << ',' << sw.design_value(p, t) << ','
            << (std::isfinite(sw.condition_number(p, t)) ? std::to_string(sw.condition_number(p, t)) : "inf") << '\n';
      f.commit();
    }
    folder.publish();
  }
  if (o.json) {
    print_json(j);
    return;
  }
  print_load_note(o.input, c);
  std::printf("Controllability of the linearised deflection dynamics (16), %s\n", c.source.c_str());
  std::printf("modes m = %d, aerial robots k = %d, theta_ar^L = %g rad, robot 1 at x = %g m\n", rep.modes,
              rep.inputs, o.theta, c.aerial_robots[0].position);
  std::printf("rank C = %d of %d (SLICOT staircase in energy coordinates) -> %s\n", rep.rank, 2 * rep.modes,
              rep.controllable ? "controllable" : "NOT controllable");
  std::printf("condition number of C = %g\n", rep.condition_number);
  std::printf("det(C_s) = %.10g   Vandermonde closed form = %.10g\n", rep.det_Cs(0), rep.det_Cs_vandermonde(0));
  const auto line = [](const char* name, const control::TheoremCondition& t) {
    std::printf("  %-9s %-5s value %.6g\n", name, t.satisfied ? "ok" : "FAIL", t.value);
  };
  std::printf("Theorem 1 conditions:\n");
  line("design", rep.design);
  line("control", rep.control);
  line("physical", rep.physical);
  std::printf("Gramian over T = %g s: min eig %.6g, max eig %.6g (%s)\n", rep.horizon, rep.gramian_min_eig,
              rep.gramian_max_eig, rep.gramian_positive_definite ? "positive definite" : "singular");
  if (o.sweep) {
    int uncontrollable = 0;
    for (Eigen::Index p = 0; p < sw.rank.rows(); ++p)
      for (Eigen::Index t = 0; t < sw.rank.cols(); ++t) uncontrollable += sw.rank(p, t) < 2 * rep.modes;
    std::printf("sweep: %d of %ld grid points not controllable\n", uncontrollable,
                static_cast<long>(sw.rank.size()));
  }
  if (!o.out.empty()) std::printf("wrote %s/controllability.json%s\n", o.out.c_str(), o.sweep ? " and controllability_sweep.csv" : "");
}

}  // namespace

void add_controllability_verb(CLI::App& app) {
  auto o = std::make_shared<ControllabilityCliOptions>();
  CLI::App* cmd = app.add_subcommand("controllability",
                                     "Controllability of the linearised load vibration dynamics (16), Theorem 1");
  add_system_options(cmd, o->input);
  cmd->add_option("--position", o->position, "Attachment position of aerial robot 1, m from the clamp")
      ->check(positive_number("m"));
  cmd->add_option("--theta-ar-rel", o->theta, "Thrust angle relative to the load frame, rad (default 0)")
      ->check(finite_number("rad"));
  cmd->add_option("--horizon", o->analysis.horizon, "Gramian horizon T, s (default: 3 periods of mode 1)")
      ->check(positive_number("s", 1e6));
  cmd->add_flag("--sweep", o->sweep, "Also sweep robot 1's position and thrust angle");
  cmd->add_option("--sweep-positions", o->sweep_positions, "Sweep: number of positions in (0, L] (default 50)")
      ->check(whole_number(1, 2147483647));
  cmd->add_option("--sweep-angles", o->sweep_angles, "Sweep: number of angles in [-pi/2, pi/2] (default 37)")
      ->check(whole_number(1, 2147483647));
  cmd->add_flag("--json", o->json, "Print one JSON object instead of text");
  cmd->add_option("--out", o->out, "Directory for controllability.json (and controllability_sweep.csv)");
  cmd->callback([o]() { run_controllability(*o); });
}

}  // namespace magmas::cli

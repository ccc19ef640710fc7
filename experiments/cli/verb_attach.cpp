// `magmas attach`: where k aerial robots should hold the load (attachment design; Theorem 1's
// design condition turned into a design tool, the paper's future work, Fig. 1). See
// magmas/design/attachment_design.hpp for the search and magmas/control/attachment_measure.hpp for
// the measure (the worst mode's input gain, with the modes recomputed for the robots' masses).
//
// Steps: (1) the load and the modes from --config; (2) the problem from the flags (k robots,
// masses, range, spacing, fixed tip); (3) the NLopt search (global, then local polishing);
// (4) output: text or --json; with --out DIR: DIR/attach.json and, for k = 1, DIR/attach_measure.png
// (the measure and each mode's gain over x, the mode nodes and the optimum marked); for k = 2,
// DIR/attach_map.png (the measure over (x1, x2), the optimum marked). Data files and gnuplot
// scripts are kept beside the figures.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/design/attachment_design.hpp"
#include "magmas/io/system_file.hpp"
#include "studies/gnuplot.hpp"

namespace magmas::cli {

namespace {

struct AttachOptions {
  std::string config;
  int robots = 0;
  std::string masses;
  int modes = -1;
  double x_min = 0.25;
  double min_spacing = 0.3;
  bool fix_tip = false;
  std::string measure = "gain";
  double horizon = 0.0;
  std::string global = "DIRECT_L", local = "COBYLA";
  int evaluations = 0;
  int profile_samples = 401, map_samples = 81;
  bool json = false;
  std::string out;
};

std::string num(double v, int digits = 6) { return format_number(v, digits); }

std::string join(const std::vector<double>& v, int digits = 6) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i], digits);
  return s;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Masses: --masses (one value for all, or one per robot), else the config's robots (exactly k of
// them, from the clamp outwards), else the config's first robot's mass for every robot.
std::vector<double> robot_masses(const AttachOptions& o, const SystemConfig& c) {
  const auto k = static_cast<std::size_t>(o.robots);
  if (!o.masses.empty()) {
    auto m = parse_number_list("--masses", o.masses);
    if (m.size() == 1) m.assign(k, m[0]);
    if (m.size() != k)
      throw InputError("--masses: " + std::to_string(m.size()) + " values ('" + o.masses + "'), expected 1 or " +
                       std::to_string(k) + " (one per robot, from the clamp outwards)");
    return m;
  }
  if (c.aerial_robots.empty())
    throw InputError(c.source + ": key `aerial_robots` is empty; give the robots' masses with --masses M1,...");
  std::vector<double> m;
  if (c.aerial_robots.size() == k)
    for (const auto& r : c.aerial_robots) m.push_back(r.mass);
  else
    m.assign(k, c.aerial_robots.front().mass);
  return m;
}

json condition_json(const control::TheoremCondition& c) { return {{"value", c.value}, {"satisfied", c.satisfied}}; }

json vec_json(const Eigen::VectorXd& v) {
  json j = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

// k = 1: the measure and every mode's gain over x, the nodes, the optimum.
std::vector<std::string> write_profile_figure(const std::string& dir, const design::AttachmentProblem& problem,
                                              const design::AttachmentDesign& d,
                                              const design::MeasureProfile& profile) {
  const std::string dat = dir + "/attach_measure.dat", png = dir + "/attach_measure.png";
  std::ostringstream os;
  os.precision(10);
  os << "# x (m)  measure mu (1/kg)";
  for (int i = 0; i < problem.modes; ++i) os << "  g_" << i + 1 << " (1/kg)";
  os << "\n";
  for (Eigen::Index s = 0; s < profile.x.size(); ++s) {
    os << profile.x(s) << ' ' << profile.measure(s);
    for (int i = 0; i < problem.modes; ++i) os << ' ' << profile.mode_gains(s, i);
    os << '\n';
  }
  write_file_atomic(dat, os.str());
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100,650 font 'Sans,11'\nset output '@OUT@'\n"
     << "set title \"Attachment measure of one aerial robot (" << num(problem.masses[0], 4)
     << " kg): mu(x) = min_i phi_i(x)^2, modes recomputed with the robot at x\"\n"
     << "set grid\nset xlabel 'attachment position x (m from the clamp)'\nset ylabel 'gain (1/kg)'\n"
     << "set key top left\nset xrange [" << profile.x(0) << ":" << profile.x(profile.x.size() - 1) << "]\n";
  for (std::size_t i = 0; i < profile.nodes.size(); ++i)
    for (double x : profile.nodes[i])
      gp << "set arrow from " << x << ", graph 0 to " << x << ", graph 1 nohead dt 2 lw 1.5 lc rgb '#7f7f7f'\n"
         << "set label \"node of mode " << i + 1 << "\\nx = " << num(x, 4) << " m\" at " << x
         << ", graph 0.92 right offset -0.5,0 textcolor rgb '#555555'\n";
  const double xo = d.positions[0];
  gp << "set label \"optimum x = " << num(xo, 5) << " m\\nmu = " << num(d.measure, 5) << " 1/kg\" at " << xo << ", "
     << d.measure << " offset 1,1\n";
  gp << "plot '" << dat << "' u 1:2 w l lw 3 lc rgb '#000000' t 'measure mu(x)'";
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  for (int i = 0; i < problem.modes; ++i)
    gp << ", \\\n     '' u 1:" << i + 3 << " w l lw 1.5 dt 3 lc rgb '" << colours[i % 6] << "' t 'mode " << i + 1
       << " gain phi_" << i + 1 << "(x)^2'";
  gp << ", \\\n     '-' u 1:2 w p pt 7 ps 2 lc rgb '#d62728' t 'optimum'\n" << xo << ' ' << d.measure << "\ne\n";
  studies::render_png(png, gp.str());
  return {dat, png, png + ".gp"};
}

// k = 2: the measure over (x1, x2), infeasible placements blank, the optimum marked.
std::vector<std::string> write_map_figure(const std::string& dir, const design::AttachmentProblem& problem,
                                          const design::AttachmentDesign& d, const design::MeasureMap& map) {
  const std::string dat = dir + "/attach_map.dat", png = dir + "/attach_map.png";
  std::ostringstream os;
  os.precision(10);
  os << "# x1 (m)  x2 (m)  measure mu (1/kg), NaN: infeasible (x2 - x1 < min spacing)\n";
  for (Eigen::Index i = 0; i < map.x.size(); ++i) {
    for (Eigen::Index j = 0; j < map.x.size(); ++j) {
      os << map.x(i) << ' ' << map.x(j) << ' ';
      if (std::isnan(map.measure(i, j)))
        os << "NaN\n";
      else
        os << map.measure(i, j) << '\n';
    }
    os << '\n';
  }
  write_file_atomic(dat, os.str());
  const double lo = map.x(0), hi = map.x(map.x.size() - 1);
  std::ostringstream gp;
  gp << "set terminal pngcairo size 900,800 font 'Sans,11'\nset output '@OUT@'\n"
     << "set title \"Attachment measure of two aerial robots (" << join(problem.masses, 4)
     << " kg): mu(x1, x2) = min_i sum_r phi_i(x_r)^2 (1/kg)\"\n"
     << "set view map\nset size ratio -1\nset pm3d map\nunset key\n"
     << "set palette defined (0 '#ffffff', 1 '#fde0a0', 2 '#f08030', 3 '#a01010', 4 '#300000')\n"
     << "set xlabel 'x_1 (m), robot nearer the clamp'\nset ylabel 'x_2 (m)'\nset cblabel 'mu (1/kg)'\n"
     << "set xrange [" << lo << ":" << hi << "]\nset yrange [" << lo << ":" << hi << "]\n"
     << "set object 1 rectangle from graph 0, 0 to graph 1, 1 behind fc rgb '#e8e8e8' fs solid noborder\n"
     << "set label \"infeasible: x_2 - x_1 < " << num(problem.min_spacing, 4) << " m\" at graph 0.6, 0.25 "
     << "textcolor rgb '#777777'\n"
     << "set label \"optimum (" << num(d.positions[0], 4) << ", " << num(d.positions[1], 4) << ") m\\nmu = "
     << num(d.measure, 4) << " 1/kg\" at graph 0.6, 0.12 front\n"
     << "splot '" << dat << "' u 1:2:3 w pm3d, \\\n"
     << "      '-' u 1:2:3 w p pt 7 ps 2.5 lc rgb '#1f77b4', '-' u 1:2:3 w p pt 6 ps 2.5 lw 2 lc rgb '#ffffff'\n";
  for (int rep = 0; rep < 2; ++rep) gp << d.positions[0] << ' ' << d.positions[1] << ' ' << d.measure << "\ne\n";
  studies::render_png(png, gp.str());
  return {dat, png, png + ".gp"};
}

void run_attach(const AttachOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string path = o.config.empty() ? default_config_path() : o.config;
  const SystemConfig c = io::load_system(path);

  // (2) The problem.
  design::AttachmentProblem p;
  p.beam = {c.load.length, c.load.EI, c.load.rhoA};
  p.modes = o.modes >= 0 ? o.modes : c.load.modes;
  if (p.modes < 1)
    throw InputError(c.source + ": key `load.modes` = " + std::to_string(p.modes) +
                     ": the design needs at least 1 mode (or give --modes N)");
  p.masses = robot_masses(o, c);
  p.x_min = o.x_min;
  p.min_spacing = o.min_spacing;
  p.fix_tip = o.fix_tip;
  if (o.measure == "gramian")
    p.measure.kind = control::AttachmentMeasureKind::kGramianMinEigenvalue;
  else if (o.measure != "gain")
    throw InputError("--measure: '" + o.measure + "', expected gain or gramian");
  p.measure.horizon = o.horizon;
  design::SearchOptions so;
  so.global_algorithm = o.global;
  so.local_algorithm = o.local;
  so.global_evaluations = o.evaluations;
  require_valid(p.validate());
  require_valid(so.validate());

  // (3) The search.
  progress("attach", "searching " + std::to_string(p.robots()) + " position(s) on [" + num(p.x_min) + ", " +
                         num(p.beam.length) + "] m with " + o.global + " + " + o.local);
  const auto ts = std::chrono::steady_clock::now();
  const auto d = design::design_attachment(p, so);
  const double search_time = seconds_since(ts);
  if (d.status == design::DesignStatus::kFailed)
    throw std::runtime_error("attachment search failed: " + d.message);
  progress("attach", "search done: " + std::to_string(d.evaluations) + " evaluations in " + num(search_time, 3) +
                         " s (" + design::to_string(d.status) + ")");
  if (d.status == design::DesignStatus::kEvaluationLimit)
    progress("attach", "warning: local polishing stopped on its evaluation cap; the best point found is reported");

  // Nodes of one robot (k = 1): the positions that Theorem 1's design condition forbids.
  // The figures show the range [x_min, L] without the fixed tip (the optimum marked in it).
  design::AttachmentProblem plotted = p;
  plotted.fix_tip = false;
  if (!(plotted.x_min > 0.0 && plotted.x_min < plotted.beam.length)) plotted.x_min = 0.1 * plotted.beam.length;
  design::MeasureProfile profile;
  if (p.robots() == 1) {
    progress("attach", "measure profile over " + std::to_string(o.profile_samples) + " positions and mode nodes");
    profile = design::measure_profile(plotted, o.profile_samples);
  }

  json j;
  j["source"] = c.source;
  j["load"] = {{"length", p.beam.length}, {"EI", p.beam.EI}, {"rhoA", p.beam.rhoA}, {"modes", p.modes}};
  j["robots"] = p.robots();
  j["masses"] = p.masses;
  j["x_min"] = p.x_min;
  j["min_spacing"] = p.min_spacing;
  j["fix_tip"] = p.fix_tip;
  j["measure_kind"] = o.measure == "gain" ? "worst_mode_gain" : "gramian_min_eigenvalue";
  j["positions"] = d.positions;
  j["measure"] = d.measure;
  j["measure_unit"] = "1/kg";
  j["global_measure"] = d.global_measure;
  j["mode_gains"] = vec_json(d.mode_gains);
  j["worst_mode"] = d.worst_mode + 1;
  j["frequencies_hz"] = vec_json(d.frequencies_hz);
  j["conditions"] = {{"design", condition_json(d.design)},
                     {"control", condition_json(d.control)},
                     {"physical", condition_json(d.physical)}};
  j["rank"] = d.rank;
  j["state_dimension"] = 2 * p.modes;
  j["controllable"] = d.controllable;
  j["evaluations"] = d.evaluations;
  j["global_evaluations"] = d.global_evaluations;
  j["local_evaluations"] = d.local_evaluations;
  j["failed_evaluations"] = d.failed_evaluations;
  j["algorithm"] = d.algorithm;
  j["status"] = design::to_string(d.status);
  j["message"] = d.message;
  j["search_time_s"] = search_time;
  if (p.robots() == 1) {
    j["nodes"] = json::array();
    for (const auto& n : profile.nodes) j["nodes"].push_back(n);
  }

  // (4) Files.
  std::vector<std::string> files;
  if (!o.out.empty()) {
    make_directories(o.out);
    if (p.robots() == 1) {
      progress("attach", "drawing " + o.out + "/attach_measure.png");
      const auto f = write_profile_figure(o.out, plotted, d, profile);
      files.insert(files.end(), f.begin(), f.end());
    } else if (p.robots() == 2) {
      progress("attach", "measure map over " + std::to_string(o.map_samples) + " x " + std::to_string(o.map_samples) +
                             " placements");
      const auto map = design::measure_map(plotted, o.map_samples);
      progress("attach", "drawing " + o.out + "/attach_map.png");
      const auto f = write_map_figure(o.out, plotted, d, map);
      files.insert(files.end(), f.begin(), f.end());
    } else {
      progress("attach", "no figure for k = " + std::to_string(p.robots()) + " (figures: k = 1 profile, k = 2 map)");
    }
    files.push_back(o.out + "/attach.json");
    j["files"] = files;
    j["total_time_s"] = seconds_since(t0);
    write_file_atomic(o.out + "/attach.json", j.dump(2) + "\n");
  }
  if (o.json) {
    j["total_time_s"] = seconds_since(t0);
    print_json(j);
    return;
  }

  std::printf("Attachment design of %d aerial robot(s) on the load of %s\n", p.robots(), c.source.c_str());
  std::printf("load: L = %s m, EI = %s N m^2, rhoA = %s kg/m, m = %d modes\n", num(p.beam.length).c_str(),
              num(p.beam.EI).c_str(), num(p.beam.rhoA).c_str(), p.modes);
  std::printf("constraints: x in [%s, %s] m, min spacing %s m%s\n", num(p.x_min).c_str(), num(p.beam.length).c_str(),
              num(p.min_spacing).c_str(), p.fix_tip ? ", last robot fixed at the tip" : "");
  std::printf("measure: %s (1/kg), modes recomputed with the robots' masses\n",
              o.measure == "gain" ? "worst mode's input gain min_i sum_r phi_i(x_r)^2"
                                  : "2 lambda_min(W_E(T)) / T, finite-horizon Gramian in energy coordinates");
  std::printf("search: %s, %d evaluations (%d global + %d local), %s s, %s\n\n", d.algorithm.c_str(), d.evaluations,
              d.global_evaluations, d.local_evaluations, num(search_time, 3).c_str(), design::to_string(d.status));
  std::printf("%5s %10s %14s %8s\n", "robot", "mass (kg)", "position (m)", "x / L");
  for (std::size_t r = 0; r < d.positions.size(); ++r)
    std::printf("%5zu %10.4g %14.6f %8.4f\n", r + 1, p.masses[r], d.positions[r], d.positions[r] / p.beam.length);
  std::printf("\nmeasure mu = %s 1/kg (worst: mode %d; global stage %s)\n", num(d.measure).c_str(), d.worst_mode + 1,
              num(d.global_measure).c_str());
  std::printf("%4s %15s %13s\n", "mode", "frequency (Hz)", "gain (1/kg)");
  for (Eigen::Index i = 0; i < d.mode_gains.size(); ++i)
    std::printf("%4ld %15.6f %13.6g\n", static_cast<long>(i + 1), d.frequencies_hz(i), d.mode_gains(i));
  if (p.robots() == 1)
    for (std::size_t i = 0; i < profile.nodes.size(); ++i)
      if (!profile.nodes[i].empty())
        std::printf("mode %zu nodes (a robot there cannot damp it): %s m\n", i + 1, join(profile.nodes[i]).c_str());
  std::printf("\nTheorem 1 at the optimum (thrust perpendicular to the load):\n");
  const auto line = [](const char* name, const control::TheoremCondition& t) {
    std::printf("  %-9s %-5s value %s\n", name, t.satisfied ? "ok" : "FAIL", num(t.value).c_str());
  };
  line("design", d.design);
  line("control", d.control);
  line("physical", d.physical);
  std::printf("rank C = %d of %d -> %s\n", d.rank, 2 * p.modes, d.controllable ? "controllable" : "NOT controllable");
  if (!files.empty()) {
    std::printf("\nwrote:");
    for (const auto& f : files) std::printf(" %s", f.c_str());
    std::printf("\n");
  }
}

}  // namespace

void add_attach_verb(CLI::App& app) {
  auto o = std::make_shared<AttachOptions>();
  CLI::App* cmd = app.add_subcommand(
      "attach", "Attachment design: where k aerial robots should hold the load (NLopt, Theorem 1's design condition)");
  cmd->add_option("--config", o->config, "System file (YAML); default experiments/configs/paper.yaml");
  cmd->add_option("--robots", o->robots, "Number of aerial robots k")->required()->check(CLI::Range(1, 12));
  cmd->add_option("--masses", o->masses,
                  "Robot masses M1,... in kg from the clamp outwards (one value: all); default: the config's robots");
  cmd->add_option("--modes", o->modes, "Modes m of the measure (default: the config's load.modes)")
      ->check(CLI::Range(1, 30));
  cmd->add_option("--x-min", o->x_min, "Lowest allowed position, m from the clamp (default 0.25)");
  cmd->add_option("--min-spacing", o->min_spacing, "Minimum distance between robots, m (default 0.3)");
  cmd->add_flag("--fix-tip", o->fix_tip, "Fix the last robot at the tip x = L");
  cmd->add_option("--measure", o->measure, "gain (worst mode's input gain, default) or gramian");
  cmd->add_option("--horizon", o->horizon, "Gramian horizon T, s (--measure gramian; default 0: automatic)");
  cmd->add_option("--global", o->global, "Global algorithm: DIRECT_L (default), CRS2 or MLSL");
  cmd->add_option("--local", o->local, "Local polishing: COBYLA (default), BOBYQA or NONE");
  cmd->add_option("--evaluations", o->evaluations, "Global evaluation budget (default 0: 200 n^1.5)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--profile-samples", o->profile_samples, "k = 1 figure: positions (default 401)")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--map-samples", o->map_samples, "k = 2 figure: grid points per axis (default 81)")
      ->check(CLI::Range(2, 2000));
  cmd->add_flag("--json", o->json, "Print one JSON object instead of text");
  cmd->add_option("--out", o->out, "Directory for attach.json and the figures (gnuplot PNG)");
  cmd->callback([o]() { run_attach(*o); });
}

}  // namespace magmas::cli

#include "studies/attach_study.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "studies/gnuplot.hpp"
#include "studies/number_list.hpp"

namespace magmas::studies {

namespace {

using json = nlohmann::json;

std::string join(const std::vector<double>& v, int digits = 6) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_number(v[i], digits);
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

}  // namespace

// The input system with the design's robots: robot r (from the clamp outwards) is the
// config's robot r when the masses are the config's k robots', a copy of the config's first
// robot when they are its mass, else a new robot of mass M with the file's default limits.
io::SystemFile attached_system(const io::SystemFile& input, const AttachOptions& o,
                               const design::AttachmentProblem& p, const design::AttachmentDesign& d) {
  io::SystemFile out = input;
  const auto& given = input.system.aerial_robots;
  auto& robots = out.system.aerial_robots;
  robots.clear();
  for (std::size_t r = 0; r < d.positions.size(); ++r) {
    AerialRobotConfig rc;
    if (o.masses.empty() && given.size() == d.positions.size())
      rc = given[r];
    else if (o.masses.empty())
      rc = given.front();
    else
      rc = io::default_robot(p.masses[r]);
    rc.mass = p.masses[r];
    rc.position = d.positions[r];
    robots.push_back(rc);
  }
  require_valid(out.system.validate());
  return out;
}

namespace {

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
     << "set title \"Attachment measure of one aerial robot (" << format_number(problem.masses[0], 4)
     << " kg): mu(x) = min_i phi_i(x)^2, modes recomputed with the robot at x\"\n"
     << "set grid\nset xlabel 'attachment position x (m from the clamp)'\nset ylabel 'gain (1/kg)'\n"
     << "set key top left\nset xrange [" << profile.x(0) << ":" << profile.x(profile.x.size() - 1) << "]\n";
  for (std::size_t i = 0; i < profile.nodes.size(); ++i)
    for (double x : profile.nodes[i])
      gp << "set arrow from " << x << ", graph 0 to " << x << ", graph 1 nohead dt 2 lw 1.5 lc rgb '#7f7f7f'\n"
         << "set label \"node of mode " << i + 1 << "\\nx = " << format_number(x, 4) << " m\" at " << x
         << ", graph 0.92 right offset -0.5,0 textcolor rgb '#555555'\n";
  const double xo = d.positions[0];
  gp << "set label \"optimum x = " << format_number(xo, 5) << " m\\nmu = " << format_number(d.measure, 5) << " 1/kg\" at " << xo << ", "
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
     << "set label \"infeasible: x_2 - x_1 < " << format_number(problem.min_spacing, 4) << " m\" at graph 0.6, 0.25 "
     << "textcolor rgb '#777777'\n"
     << "set label \"optimum (" << format_number(d.positions[0], 4) << ", " << format_number(d.positions[1], 4) << ") m\\nmu = "
     << format_number(d.measure, 4) << " 1/kg\" at graph 0.6, 0.12 front\n"
     << "splot '" << dat << "' u 1:2:3 w pm3d, \\\n"
     << "      '-' u 1:2:3 w p pt 7 ps 2.5 lc rgb '#1f77b4', '-' u 1:2:3 w p pt 6 ps 2.5 lw 2 lc rgb '#ffffff'\n";
  for (int rep = 0; rep < 2; ++rep) gp << d.positions[0] << ' ' << d.positions[1] << ' ' << d.measure << "\ne\n";
  studies::render_png(png, gp.str());
  return {dat, png, png + ".gp"};
}

}  // namespace

ValidationError AttachOptions::validate() const {
  if (robots < 1 || robots > 12)
    return "--robots: " + std::to_string(robots) + ", expected the number of aerial robots in 1..12";
  if (modes >= 0 && (modes < 1 || modes > 30)) return "--modes: " + std::to_string(modes) + ", expected 1..30";
  if (measure != "gain" && measure != "gramian") return "--measure: '" + measure + "', expected gain or gramian";
  if (search.global_evaluations < 0)
    return "--evaluations: " + std::to_string(search.global_evaluations) + ", expected >= 0";
  if (profile_samples < 2 || profile_samples > 100000)
    return "--profile-samples: " + std::to_string(profile_samples) + ", expected 2..100000";
  if (map_samples < 2 || map_samples > 2000)
    return "--map-samples: " + std::to_string(map_samples) + ", expected 2..2000";
  return std::nullopt;
}

design::AttachmentProblem attach_problem(const SystemConfig& c, const AttachOptions& o) {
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
  if (o.measure == "gramian") p.measure.kind = control::AttachmentMeasureKind::kGramianMinEigenvalue;
  p.measure.horizon = o.horizon;
  require_valid(p.validate());
  return p;
}

AttachResult run_attach(const io::SystemFile& input, const AttachOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const SystemConfig& c = input.system;
  require_valid(o.validate());
  const auto say = [&o](const std::string& m) {
    if (o.progress) o.progress(m);
  };

  // (2) The problem.
  const design::AttachmentProblem p = attach_problem(c, o);
  const design::SearchOptions& so = o.search;
  require_valid(so.validate());

  // (3) The search.
  say("searching " + std::to_string(p.robots()) + " position(s) on [" + format_number(p.x_min, 6) + ", " +
                         format_number(p.beam.length, 6) + "] m with " + so.global_algorithm + " + " + so.local_algorithm);
  const auto ts = std::chrono::steady_clock::now();
  const auto d = design::design_attachment(p, so);
  const double search_time = seconds_since(ts);
  if (d.status == design::DesignStatus::kFailed)
    throw std::runtime_error("attachment search failed: " + d.message);
  say("search done: " + std::to_string(d.evaluations) + " evaluations in " + format_number(search_time, 3) +
                         " s (" + design::to_string(d.status) + ")");
  if (d.status == design::DesignStatus::kEvaluationLimit)
    say("warning: local polishing stopped on its evaluation cap; the best point found is reported");

  // Nodes of one robot (k = 1): the positions that Theorem 1's design condition forbids.
  // The figures show the range [x_min, L] without the fixed tip (the optimum marked in it).
  design::AttachmentProblem plotted = p;
  plotted.fix_tip = false;
  if (!(plotted.x_min > 0.0 && plotted.x_min < plotted.beam.length)) plotted.x_min = 0.1 * plotted.beam.length;
  design::MeasureProfile profile;
  if (p.robots() == 1) {
    say("measure profile over " + std::to_string(o.profile_samples) + " positions and mode nodes");
    profile = design::measure_profile(plotted, o.profile_samples);
  }

  // (4) The attached system.
  io::SystemFile attached = attached_system(input, o, p, d);

  json j;
  j["source"] = c.source;
  j["load_file"] = o.load_file.empty() ? json(nullptr) : json(o.load_file);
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
  j["system_file"] = o.out_dir.empty() ? json(nullptr) : json(o.out_dir + "/system.yaml");
  if (p.robots() == 1) {
    j["nodes"] = json::array();
    for (const auto& n : profile.nodes) j["nodes"].push_back(n);
  }

  // (5) Files.
  std::vector<std::string> files;
  if (!o.out_dir.empty()) {
    make_directories(o.out_dir);
    std::string comment = "Written by magmas attach --robots " + std::to_string(p.robots()) + ": the system of " +
                          c.source + (o.load_file.empty() ? "" : " with the load of " + o.load_file + " (--load)") +
                          ",\nits aerial robots at the optimum of the attachment design (measure " +
                          format_number(d.measure, 6) + " 1/kg, " + design::to_string(d.status) +
                          "); attach.json beside it has the report.\nLoad it with --config on any verb.";
    io::write_system_file(o.out_dir + "/system.yaml", attached, comment,
                          c.source + ": " + std::to_string(p.robots()) + " aerial robot(s) at the attach optimum");
    files.push_back(o.out_dir + "/system.yaml");
    if (!o.figures) {
      say("no figures (--no-figures)");
    } else if (p.robots() == 1) {
      say("drawing " + o.out_dir + "/attach_measure.png");
      const auto f = write_profile_figure(o.out_dir, plotted, d, profile);
      files.insert(files.end(), f.begin(), f.end());
    } else if (p.robots() == 2) {
      say("measure map over " + std::to_string(o.map_samples) + " x " + std::to_string(o.map_samples) +
                             " placements");
      const auto map = design::measure_map(plotted, o.map_samples);
      say("drawing " + o.out_dir + "/attach_map.png");
      const auto f = write_map_figure(o.out_dir, plotted, d, map);
      files.insert(files.end(), f.begin(), f.end());
    } else {
      say("no figure for k = " + std::to_string(p.robots()) + " (figures: k = 1 profile, k = 2 map)");
    }
    files.push_back(o.out_dir + "/attach.json");
    j["files"] = files;
    j["total_time_s"] = seconds_since(t0);
    write_file_atomic(o.out_dir + "/attach.json", j.dump(2) + "\n");
  }
  AttachResult result;
  result.problem = std::move(p);
  result.plotted = std::move(plotted);
  result.design = d;
  result.system = std::move(attached);
  result.profile = std::move(profile);
  result.search_time = search_time;
  result.report = std::move(j);
  result.files = std::move(files);
  return result;
}

void print_attach_report(const AttachResult& result, const AttachOptions& o, const SystemConfig& c) {
  const auto& p = result.problem;
  const auto& d = result.design;
  const auto& profile = result.profile;
  const auto& files = result.files;
  const double search_time = result.search_time;
  std::printf("Attachment design of %d aerial robot(s) on the load of %s\n", p.robots(), c.source.c_str());
  std::printf("load: L = %s m, EI = %s N m^2, rhoA = %s kg/m, m = %d modes\n", format_number(p.beam.length, 6).c_str(),
              format_number(p.beam.EI, 6).c_str(), format_number(p.beam.rhoA, 6).c_str(), p.modes);
  std::printf("constraints: x in [%s, %s] m, min spacing %s m%s\n", format_number(p.x_min, 6).c_str(), format_number(p.beam.length, 6).c_str(),
              format_number(p.min_spacing, 6).c_str(), p.fix_tip ? ", last robot fixed at the tip" : "");
  std::printf("measure: %s (1/kg), modes recomputed with the robots' masses\n",
              o.measure == "gain" ? "worst mode's input gain min_i sum_r phi_i(x_r)^2"
                                  : "2 lambda_min(W_E(T)) / T, finite-horizon Gramian in energy coordinates");
  std::printf("search: %s, %d evaluations (%d global + %d local), %s s, %s\n\n", d.algorithm.c_str(), d.evaluations,
              d.global_evaluations, d.local_evaluations, format_number(search_time, 3).c_str(), design::to_string(d.status));
  std::printf("%5s %10s %14s %8s\n", "robot", "mass (kg)", "position (m)", "x / L");
  for (std::size_t r = 0; r < d.positions.size(); ++r)
    std::printf("%5zu %10.4g %14.6f %8.4f\n", r + 1, p.masses[r], d.positions[r], d.positions[r] / p.beam.length);
  std::printf("\nmeasure mu = %s 1/kg (worst: mode %d; global stage %s)\n", format_number(d.measure, 6).c_str(), d.worst_mode + 1,
              format_number(d.global_measure, 6).c_str());
  std::printf("%4s %15s %13s\n", "mode", "frequency (Hz)", "gain (1/kg)");
  for (Eigen::Index i = 0; i < d.mode_gains.size(); ++i)
    std::printf("%4ld %15.6f %13.6g\n", static_cast<long>(i + 1), d.frequencies_hz(i), d.mode_gains(i));
  if (p.robots() == 1)
    for (std::size_t i = 0; i < profile.nodes.size(); ++i)
      if (!profile.nodes[i].empty())
        std::printf("mode %zu nodes (a robot there cannot damp it): %s m\n", i + 1, join(profile.nodes[i]).c_str());
  std::printf("\nTheorem 1 at the optimum (thrust perpendicular to the load):\n");
  const auto line = [](const char* name, const control::TheoremCondition& t) {
    std::printf("  %-9s %-5s value %s\n", name, t.satisfied ? "ok" : "FAIL", format_number(t.value, 6).c_str());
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


}  // namespace magmas::studies

// Attachment design search (NLopt): see magmas/design/attachment_design.hpp.
#include "magmas/design/attachment_design.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::design {

namespace {

double upper_free(const AttachmentProblem& p) {
  return p.fix_tip ? p.beam.length - p.min_spacing : p.beam.length;
}

double span(const AttachmentProblem& p) {
  const int n = free_robots(p);
  return upper_free(p) - p.x_min - (n - 1) * p.min_spacing;
}

const char* nlopt_result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "SUCCESS";
    case nlopt::STOPVAL_REACHED: return "STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "FTOL_REACHED";
    case nlopt::XTOL_REACHED: return "XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED: return "MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED: return "MAXTIME_REACHED";
    case nlopt::FAILURE: return "FAILURE";
    case nlopt::INVALID_ARGS: return "INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY: return "OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED: return "ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP: return "FORCED_STOP";
    default: return "UNKNOWN";
  }
}

// Evaluation context shared by both stages: counts, failures, the best point seen.
struct Search {
  const AttachmentProblem& problem;
  int evaluations = 0;
  int failed = 0;
  std::string first_failure;
  double best = -1.0;
  std::vector<double> best_u;
  // cache of the last point for the epigraph constraints (NLopt calls them at the objective's points)
  std::vector<double> last_u;
  Eigen::VectorXd last_gains;
  double last_measure = 0.0;

  explicit Search(const AttachmentProblem& p) : problem(p) {}

  // Gains and measure at u; a failed modal solve scores 0 (never NaN into NLopt).
  void evaluate(const double* u, unsigned n) {
    std::vector<double> uu(u, u + n);
    if (uu == last_u && last_gains.size() > 0) return;
    ++evaluations;
    last_u = uu;
    try {
      std::vector<PointMass> robots;
      const auto x = placement_from_unit(problem, uu);
      for (std::size_t r = 0; r < x.size(); ++r) robots.push_back({x[r], problem.masses[r]});
      const auto e = control::evaluate_attachment(problem.beam, robots, problem.modes, problem.measure);
      last_gains = e.mode_gains;
      last_measure = std::isfinite(e.measure) ? e.measure : 0.0;
    } catch (const std::exception& ex) {
      ++failed;
      if (first_failure.empty()) first_failure = ex.what();
      last_gains = Eigen::VectorXd::Zero(problem.modes);
      last_measure = 0.0;
    }
    if (last_measure > best) {
      best = last_measure;
      best_u = uu;
    }
  }
};

double objective(unsigned n, const double* u, double* grad, void* data) {
  auto* s = static_cast<Search*>(data);
  if (grad) std::fill(grad, grad + n, 0.0);  // derivative-free algorithms only
  s->evaluate(u, n);
  return s->last_measure;
}

// Epigraph: v = (s, t); maximise t.
double epigraph_objective(unsigned n, const double* v, double* grad, void*) {
  if (grad) {
    std::fill(grad, grad + n, 0.0);
    grad[n - 1] = 1.0;
  }
  return v[n - 1];
}

// t - g_i(x(s)) <= 0, i = 1..m.
void epigraph_constraints(unsigned m, double* result, unsigned n, const double* v, double* grad, void* data) {
  auto* s = static_cast<Search*>(data);
  if (grad) std::fill(grad, grad + m * n, 0.0);
  s->evaluate(v, n - 1);
  for (unsigned i = 0; i < m; ++i) result[i] = v[n - 1] - s->last_gains(i);
}

nlopt::algorithm global_algorithm(const std::string& name) {
  if (name == "DIRECT_L") return nlopt::GN_DIRECT_L;
  if (name == "CRS2") return nlopt::GN_CRS2_LM;
  if (name == "MLSL") return nlopt::GN_MLSL_LDS;
  throw InputError("design: global algorithm '" + name + "', expected DIRECT_L, CRS2 or MLSL");
}

}  // namespace

const char* to_string(DesignStatus s) {
  switch (s) {
    case DesignStatus::kSuccess: return "success";
    case DesignStatus::kEvaluationLimit: return "evaluation_limit";
    case DesignStatus::kFailed: return "failed";
  }
  return "failed";
}

int free_robots(const AttachmentProblem& p) { return p.robots() - (p.fix_tip ? 1 : 0); }

ValidationError AttachmentProblem::validate() const {
  const double L = beam.length;
  if (!(L > 0.0) || !(beam.EI > 0.0) || !(beam.rhoA > 0.0) || !std::isfinite(L) || !std::isfinite(beam.EI) ||
      !std::isfinite(beam.rhoA))
    return "design: load length = " + format_number(L) + " m, EI = " + format_number(beam.EI) + " N m^2, rhoA = " +
                     format_number(beam.rhoA) + " kg/m; expected all finite and > 0";
  if (modes < 1 || modes > 30)
    return "design: modes = " + std::to_string(modes) + ", expected 1..30";
  if (masses.empty()) return "design: robots = 0, expected at least one aerial robot";
  for (std::size_t r = 0; r < masses.size(); ++r)
    if (!(masses[r] > 0.0) || !std::isfinite(masses[r]))
      return "design: mass of robot " + std::to_string(r + 1) + " = " + format_number(masses[r]) +
                       " kg, expected a finite value > 0";
  if (!(min_spacing >= 0.0) || !std::isfinite(min_spacing))
    return "design: min spacing = " + format_number(min_spacing) + " m, expected finite >= 0";
  if (measure.kind == control::AttachmentMeasureKind::kGramianMinEigenvalue &&
      !(measure.horizon >= 0.0 && std::isfinite(measure.horizon)))
    return "design: Gramian horizon = " + format_number(measure.horizon) + " s, expected finite >= 0 (0: default)";
  const int n = free_robots(*this);
  if (n == 0) return std::nullopt;  // one robot, fixed at the tip: x_min is irrelevant
  if (!(x_min > 0.0 && x_min <= L))
    return "design: x_min = " + format_number(x_min) + " m, expected in (0, L = " + format_number(L) + " m]";
  const double S = span(*this);
  if (S < -1e-12 * L) {
    std::string need = "x_min + (n - 1) d = " + format_number(x_min) + " + " + std::to_string(n - 1) + " * " +
                       format_number(min_spacing) + " = " + format_number(x_min + (n - 1) * min_spacing) + " m";
    return "design: " + std::to_string(robots()) + " robots with min spacing d = " + format_number(min_spacing) +
                     " m do not fit: " + need + " exceeds " +
                     (fix_tip ? "L - d = " + format_number(L - min_spacing) + " m (the last robot fixed at the tip)"
                              : "L = " + format_number(L) + " m") +
                     "; reduce the spacing, x_min or the number of robots";
  }
  return std::nullopt;
}

ValidationError SearchOptions::validate() const {
  if (global_algorithm != "DIRECT_L" && global_algorithm != "CRS2" && global_algorithm != "MLSL")
    return "design: global algorithm '" + global_algorithm + "', expected DIRECT_L, CRS2 or MLSL";
  if (local_algorithm != "COBYLA" && local_algorithm != "BOBYQA" && local_algorithm != "NONE")
    return "design: local algorithm '" + local_algorithm + "', expected COBYLA, BOBYQA or NONE";
  if (global_evaluations < 0)
    return "design: global evaluations = " + std::to_string(global_evaluations) + ", expected >= 0";
  if (local_evaluations < 0)
    return "design: local evaluations = " + std::to_string(local_evaluations) + ", expected >= 0";
  if (!(local_xtol > 0.0)) return "design: local xtol = " + format_number(local_xtol) + ", expected > 0";
  return std::nullopt;
}

std::vector<double> placement_from_unit(const AttachmentProblem& p, const std::vector<double>& u) {
  const int n = free_robots(p);
  if (static_cast<int>(u.size()) != n)
    throw InputError("design: " + std::to_string(u.size()) + " unit coordinates, expected " + std::to_string(n) +
                     " (free robots)");
  std::vector<double> s(u);
  for (double& v : s) v = std::clamp(v, 0.0, 1.0);
  std::sort(s.begin(), s.end());
  const double S = std::max(0.0, span(p));
  std::vector<double> x(p.robots());
  for (int j = 0; j < n; ++j) x[j] = std::min(p.x_min + j * p.min_spacing + S * s[j], p.beam.length);
  if (p.fix_tip) x.back() = p.beam.length;
  return x;
}

double placement_measure(const AttachmentProblem& p, const std::vector<double>& positions) {
  if (positions.size() != p.masses.size())
    throw InputError("design: " + std::to_string(positions.size()) + " positions, expected one per robot (" +
                     std::to_string(p.masses.size()) + ")");
  std::vector<PointMass> robots;
  for (std::size_t r = 0; r < positions.size(); ++r) robots.push_back({positions[r], p.masses[r]});
  return control::attachment_measure(p.beam, robots, p.modes, p.measure);
}

AttachmentDesign design_attachment(const AttachmentProblem& problem, const SearchOptions& options) {
  require_valid(problem.validate());
  require_valid(options.validate());
  const int n = free_robots(problem);
  Search search(problem);
  AttachmentDesign d;
  d.masses = problem.masses;
  std::ostringstream msg;
  bool failed = false;

  if (n == 0 || span(problem) <= 0.0) {
    // A single feasible placement: nothing to search.
    d.algorithm = "none (single feasible placement)";
    std::vector<double> u(n, 0.0);
    search.evaluate(u.data(), static_cast<unsigned>(n));
    d.status = DesignStatus::kSuccess;
    msg << "single feasible placement evaluated";
  } else {
    // Stage 1: global.
    const int budget = options.global_evaluations > 0
                           ? options.global_evaluations
                           : static_cast<int>(std::ceil(200.0 * std::pow(static_cast<double>(n), 1.5)));
    nlopt::srand(options.seed);
    nlopt::opt global(global_algorithm(options.global_algorithm), static_cast<unsigned>(n));
    global.set_lower_bounds(std::vector<double>(n, 0.0));
    global.set_upper_bounds(std::vector<double>(n, 1.0));
    global.set_max_objective(objective, &search);
    global.set_maxeval(budget);
    if (options.global_algorithm == "MLSL") {
      nlopt::opt local(nlopt::LN_BOBYQA, static_cast<unsigned>(n));
      local.set_xtol_rel(1e-4);
      global.set_local_optimizer(local);
    }
    std::vector<double> u(n, 0.5);
    double f = 0.0;
    try {
      const auto r = global.optimize(u, f);
      msg << "global " << options.global_algorithm << ": " << nlopt_result_name(r);
    } catch (const std::exception& e) {
      msg << "global " << options.global_algorithm << " failed: " << e.what();
      failed = search.best_u.empty();
    }
    d.global_evaluations = search.evaluations;
    d.global_measure = std::max(search.best, 0.0);
    d.algorithm = options.global_algorithm;

    // Stage 2: local polishing from the best point of stage 1 (sorted: the ordered copy).
    d.status = DesignStatus::kSuccess;
    if (options.local_algorithm != "NONE" && !search.best_u.empty() && options.local_evaluations > 0) {
      std::vector<double> s0 = search.best_u;
      std::sort(s0.begin(), s0.end());
      const bool epigraph = options.local_algorithm == "COBYLA" &&
                            problem.measure.kind == control::AttachmentMeasureKind::kWorstModeGain;
      const double step = 0.5 / std::pow(static_cast<double>(budget), 1.0 / n);  // ~ the global resolution
      try {
        nlopt::result r;
        if (epigraph) {
          nlopt::opt local(nlopt::LN_COBYLA, static_cast<unsigned>(n + 1));
          std::vector<double> lo(n + 1, 0.0), hi(n + 1, 1.0);
          const double t0 = search.best;
          hi[n] = 4.0 * t0 + 1.0;
          local.set_lower_bounds(lo);
          local.set_upper_bounds(hi);
          local.set_max_objective(epigraph_objective, nullptr);
          local.add_inequality_mconstraint(epigraph_constraints, &search,
                                           std::vector<double>(problem.modes, 1e-12 * (t0 + 1e-300)));
          std::vector<double> step_v(n + 1, step);
          step_v[n] = 0.05 * t0 + 1e-12;
          local.set_initial_step(step_v);
          local.set_xtol_rel(options.local_xtol);
          local.set_maxeval(options.local_evaluations);
          std::vector<double> v(s0);
          v.push_back(t0);
          double t = 0.0;
          r = local.optimize(v, t);
          d.algorithm += " + COBYLA (epigraph)";
        } else {
          nlopt::opt local(options.local_algorithm == "COBYLA" ? nlopt::LN_COBYLA : nlopt::LN_BOBYQA,
                           static_cast<unsigned>(n));
          local.set_lower_bounds(std::vector<double>(n, 0.0));
          local.set_upper_bounds(std::vector<double>(n, 1.0));
          local.set_max_objective(objective, &search);
          local.set_initial_step(std::vector<double>(n, step));
          local.set_xtol_rel(options.local_xtol);
          local.set_maxeval(options.local_evaluations);
          double fl = 0.0;
          r = local.optimize(s0, fl);
          d.algorithm += " + " + options.local_algorithm;
        }
        msg << "; local " << options.local_algorithm << ": " << nlopt_result_name(r);
        if (r == nlopt::MAXEVAL_REACHED || r == nlopt::MAXTIME_REACHED) d.status = DesignStatus::kEvaluationLimit;
      } catch (const std::exception& e) {
        // Polishing failed (e.g. NLopt's roundoff limit): the best point so far stands.
        msg << "; local " << options.local_algorithm << " stopped: " << e.what();
        d.algorithm += " + " + options.local_algorithm;
      }
    }
    d.local_evaluations = search.evaluations - d.global_evaluations;
    if (failed) d.status = DesignStatus::kFailed;
  }

  d.evaluations = search.evaluations;
  d.failed_evaluations = search.failed;
  if (search.failed > 0) msg << "; " << search.failed << " evaluations failed (first: " << search.first_failure << ")";
  if (search.best_u.empty() && n > 0) {
    d.status = DesignStatus::kFailed;
    d.message = msg.str();
    return d;
  }

  // The best point seen (both stages count), re-evaluated in full.
  d.positions = placement_from_unit(problem, n == 0 ? std::vector<double>{} : search.best_u);
  std::vector<PointMass> robots;
  std::vector<control::ThrustAttachment> thrusts;
  for (std::size_t r = 0; r < d.positions.size(); ++r) {
    robots.push_back({d.positions[r], problem.masses[r]});
    thrusts.push_back({d.positions[r], 0.0});
  }
  try {
    const auto e = control::evaluate_attachment(problem.beam, robots, problem.modes, problem.measure);
    d.measure = e.measure;
    d.mode_gains = e.mode_gains;
    d.worst_mode = e.worst_mode;
    d.frequencies_hz = e.beam.frequencies_hz();
    const auto report = control::analyse_controllability(e.beam, thrusts);
    d.design = report.design;
    d.control = report.control;
    d.physical = report.physical;
    d.rank = report.rank;
    d.controllable = report.controllable;
  } catch (const std::exception& ex) {
    d.status = DesignStatus::kFailed;
    msg << "; evaluation at the optimum failed: " << ex.what();
  }
  d.message = msg.str();
  return d;
}

MeasureProfile measure_profile(const AttachmentProblem& problem, int samples) {
  require_valid(problem.validate());
  if (problem.robots() != 1)
    throw InputError("design: measure profile needs k = 1 robot, got " + std::to_string(problem.robots()));
  if (samples < 2) throw InputError("design: profile samples = " + std::to_string(samples) + ", expected >= 2");
  const double L = problem.beam.length;
  const double lo = problem.fix_tip ? L : problem.x_min;
  MeasureProfile p;
  p.x = Eigen::VectorXd::LinSpaced(samples, lo, L);
  p.measure.resize(samples);
  p.mode_gains.resize(samples, problem.modes);
  for (int s = 0; s < samples; ++s) {
    const auto e =
        control::evaluate_attachment(problem.beam, {{p.x(s), problem.masses[0]}}, problem.modes, problem.measure);
    p.measure(s) = e.measure;
    p.mode_gains.row(s) = e.mode_gains.transpose();
  }
  p.nodes.resize(problem.modes);
  if (lo < L)
    for (int i = 0; i < problem.modes; ++i)
      p.nodes[i] = control::attachment_nodes(problem.beam, problem.masses[0], problem.modes, i, lo, L);
  return p;
}

MeasureMap measure_map(const AttachmentProblem& problem, int samples) {
  require_valid(problem.validate());
  if (problem.robots() != 2 || problem.fix_tip)
    throw InputError("design: measure map needs k = 2 robots without a fixed tip, got k = " +
                     std::to_string(problem.robots()) + (problem.fix_tip ? " with the tip fixed" : ""));
  if (samples < 2) throw InputError("design: map samples = " + std::to_string(samples) + ", expected >= 2");
  MeasureMap m;
  m.x = Eigen::VectorXd::LinSpaced(samples, problem.x_min, problem.beam.length);
  m.measure = Eigen::MatrixXd::Constant(samples, samples, std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i < samples; ++i)
    for (int j = 0; j < samples; ++j)
      if (m.x(j) - m.x(i) >= problem.min_spacing && m.x(j) > m.x(i))
        m.measure(i, j) = placement_measure(problem, {m.x(i), m.x(j)});
  return m;
}

}  // namespace magmas::design

// magmas.attach: where k aerial robots should hold the load (magmas/design/attachment_design.hpp,
// the NLopt search behind `magmas attach`; Theorem 1's design condition turned into a design tool).
//
// The problem is built from the System as experiments/studies/attach_study.cpp builds it (the same
// defaults, the same robot masses and the same attached system), so that the numbers are the CLI's.
// A failed search is not an exception: status "failed" and the message (the CLI exits instead).
#include <cmath>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/design/attachment_design.hpp"
#include "magmas/core/format.hpp"
#include "py_common.hpp"
#include "studies/attach_study.hpp"

namespace magmas::python {

namespace {

/// What magmas.attach returns (the keys of `magmas attach --json`, plus the attached System).
struct AttachResult {
  std::string status;   ///< "success", "evaluation_limit" or "failed"
  std::string message;  ///< NLopt's return codes, failures
  bool success = false; ///< status != "failed"
  Eigen::VectorXd positions, masses;  ///< (k,) m from the clamp (increasing), kg
  double measure = 0.0, global_measure = 0.0;  ///< 1/kg
  std::string measure_kind;                    ///< "worst_mode_gain" or "gramian_min_eigenvalue"
  Eigen::VectorXd mode_gains;                  ///< (m,) 1/kg
  int worst_mode = 0;                          ///< 1-based, as the CLI's JSON
  Eigen::VectorXd frequencies_hz;              ///< (m,) with the robots at `positions`
  py::dict conditions;                         ///< design/control/physical: {"value", "satisfied"}
  int rank = 0, state_dimension = 0;
  bool controllable = false;
  int evaluations = 0, global_evaluations = 0, local_evaluations = 0, failed_evaluations = 0;
  std::string algorithm;
  double x_min = 0.0, min_spacing = 0.0;
  bool fix_tip = false;
  int modes = 0;
  std::optional<System> system;  ///< the input system with the k robots at the optimum (None if failed)
};

py::dict condition_dict(const control::TheoremCondition& c) {
  py::dict d;
  d["value"] = c.value;
  d["satisfied"] = c.satisfied;
  return d;
}

/// `masses` (one value for all robots, or one per robot, kg, from the clamp outwards) checked with
/// the Python names, as AttachOptions::masses text ("" for None: the study's rule, the config's).
std::string masses_text(const std::optional<std::variant<double, std::vector<double>>>& masses, int k) {
  if (!masses) return "";
  std::vector<double> m = std::holds_alternative<double>(*masses) ? std::vector<double>{std::get<double>(*masses)}
                                                                  : std::get<std::vector<double>>(*masses);
  if (m.size() != 1 && m.size() != static_cast<std::size_t>(k))
    throw InputError("masses: " + std::to_string(m.size()) + " values, expected 1 or k = " + std::to_string(k) +
                     " (one per robot, kg, from the clamp outwards)");
  std::string text;
  for (std::size_t r = 0; r < m.size(); ++r) {
    if (!(m[r] > 0.0) || !std::isfinite(m[r]))
      throw InputError("masses[" + std::to_string(r) + "]: " + std::to_string(m[r]) + ", expected a finite mass > 0 kg");
    if (!text.empty()) text += ',';
    text += format_number(m[r], 17);  // reads back exactly
  }
  return text;
}

AttachResult attach(const System& s, int k, const std::optional<std::variant<double, std::vector<double>>>& masses,
                    std::optional<int> modes, double x_min, double min_spacing, bool fix_tip, const std::string& measure,
                    double horizon, const std::string& global_algorithm, const std::string& local_algorithm,
                    int evaluations, int local_evaluations, double local_xtol, unsigned seed) {
  const SystemConfig& c = s.config();
  // Checks with the Python names (the library's messages name the CLI's flags or its fields).
  if (k < 1 || k > 12) throw InputError("k: " + std::to_string(k) + ", expected the number of aerial robots in 1..12");
  if (modes && (*modes < 1 || *modes > 30)) throw InputError("modes: " + std::to_string(*modes) + ", expected 1..30");
  if (measure != "gain" && measure != "gramian") throw InputError("measure: '" + measure + "', expected 'gain' or 'gramian'");
  if (!std::isfinite(x_min)) throw InputError("x_min: expected a finite position, m");
  if (!(min_spacing >= 0.0) || !std::isfinite(min_spacing))
    throw InputError("min_spacing: " + std::to_string(min_spacing) + ", expected finite >= 0 m");
  if (!(horizon >= 0.0) || !std::isfinite(horizon))
    throw InputError("horizon: " + std::to_string(horizon) + ", expected finite >= 0 s (0: automatic)");
  if (evaluations < 0) throw InputError("evaluations: " + std::to_string(evaluations) + ", expected >= 0 (0: 200 n^1.5)");
  if (local_evaluations < 0)
    throw InputError("local_evaluations: " + std::to_string(local_evaluations) + ", expected >= 0");

  if (!c.aerial_robots.size() && !masses)
    throw InputError("masses: the system has no aerial robots; give the robots' masses (kg)");
  // The problem and the attached system are the study's (attach_study.hpp), so the numbers are the CLI's.
  studies::AttachOptions o;
  o.robots = k;
  o.masses = masses_text(masses, k);
  o.modes = modes ? *modes : -1;
  if (!modes && c.load.modes < 1) throw InputError("modes: the system's load has no modes; give modes=N (1..30)");
  o.x_min = x_min;
  o.min_spacing = min_spacing;
  o.fix_tip = fix_tip;
  o.measure = measure;
  o.horizon = horizon;
  design::SearchOptions& so = o.search;
  so.global_algorithm = global_algorithm;
  so.local_algorithm = local_algorithm;
  so.global_evaluations = evaluations;
  so.local_evaluations = local_evaluations;
  so.local_xtol = local_xtol;
  so.seed = seed;
  design::AttachmentProblem p;
  try {
    p = studies::attach_problem(c, o);
  } catch (const InputError& e) {
    throw InputError(std::string("attach: ") + e.what());  // infeasible (spacing, x_min): names the quantity
  }
  if (auto e = so.validate()) throw InputError("global_algorithm/local_algorithm/local_xtol: " + *e);

  design::AttachmentDesign d;
  {
    py::gil_scoped_release release;  // pure C++ (no Python callbacks)
    d = design::design_attachment(p, so);
  }

  AttachResult r;
  r.status = design::to_string(d.status);
  r.message = d.message;
  r.success = d.status != design::DesignStatus::kFailed;
  r.positions = Eigen::Map<const Eigen::VectorXd>(d.positions.data(), static_cast<Eigen::Index>(d.positions.size()));
  r.masses = Eigen::Map<const Eigen::VectorXd>(p.masses.data(), static_cast<Eigen::Index>(p.masses.size()));
  r.measure = d.measure;
  r.global_measure = d.global_measure;
  r.measure_kind = measure == "gain" ? "worst_mode_gain" : "gramian_min_eigenvalue";
  r.mode_gains = d.mode_gains;
  r.worst_mode = d.worst_mode + 1;
  r.frequencies_hz = d.frequencies_hz;
  r.conditions["design"] = condition_dict(d.design);
  r.conditions["control"] = condition_dict(d.control);
  r.conditions["physical"] = condition_dict(d.physical);
  r.rank = d.rank;
  r.state_dimension = 2 * p.modes;
  r.controllable = d.controllable;
  r.evaluations = d.evaluations;
  r.global_evaluations = d.global_evaluations;
  r.local_evaluations = d.local_evaluations;
  r.failed_evaluations = d.failed_evaluations;
  r.algorithm = d.algorithm;
  r.x_min = p.x_min;
  r.min_spacing = p.min_spacing;
  r.fix_tip = p.fix_tip;
  r.modes = p.modes;

  if (r.success && d.positions.size() == p.masses.size()) {
    io::SystemFile out = studies::attached_system(*s.file, o, p, d);
    r.system = System::make(std::move(out), s.source + " (attach optimum)");
  }
  return r;
}

}  // namespace

void bind_design(py::module_& m) {
  py::class_<AttachResult>(m, "AttachResult", R"doc(
The result of magmas.attach (the keys of `magmas attach --json`). SI units; the measure in 1/kg.
A failed search has status "failed", success False, system None (no exception).)doc")
      .def_readonly("status", &AttachResult::status, "'success', 'evaluation_limit' (best point found) or 'failed'")
      .def_readonly("message", &AttachResult::message, "NLopt's return codes, failures")
      .def_readonly("success", &AttachResult::success, "status != 'failed'")
      .def_readonly("positions", &AttachResult::positions, "(k,) robot positions, m from the clamp, increasing")
      .def_readonly("masses", &AttachResult::masses, "(k,) robot masses, kg, from the clamp outwards")
      .def_readonly("measure", &AttachResult::measure, "attachment measure mu at `positions`, 1/kg")
      .def_readonly("global_measure", &AttachResult::global_measure, "best measure of the global stage, 1/kg")
      .def_readonly("measure_kind", &AttachResult::measure_kind, "'worst_mode_gain' or 'gramian_min_eigenvalue'")
      .def_readonly("mode_gains", &AttachResult::mode_gains, "(m,) g_i = sum_r phi_i(x_r)^2 at `positions`, 1/kg")
      .def_readonly("worst_mode", &AttachResult::worst_mode, "the mode of least gain, 1-based")
      .def_readonly("frequencies_hz", &AttachResult::frequencies_hz, "(m,) load frequencies with the robots placed, Hz")
      .def_readonly("conditions", &AttachResult::conditions,
                    "Theorem 1 at the optimum: {'design'|'control'|'physical': {'value', 'satisfied'}}")
      .def_readonly("rank", &AttachResult::rank, "rank of the controllability matrix")
      .def_readonly("state_dimension", &AttachResult::state_dimension, "2 m")
      .def_readonly("controllable", &AttachResult::controllable, "rank == state_dimension")
      .def_readonly("evaluations", &AttachResult::evaluations, "measure evaluations in total")
      .def_readonly("global_evaluations", &AttachResult::global_evaluations, "of the global stage")
      .def_readonly("local_evaluations", &AttachResult::local_evaluations, "of the local stage")
      .def_readonly("failed_evaluations", &AttachResult::failed_evaluations, "evaluations whose modal solve failed")
      .def_readonly("algorithm", &AttachResult::algorithm, "e.g. 'DIRECT_L + COBYLA (epigraph)'")
      .def_readonly("x_min", &AttachResult::x_min, "lowest allowed position, m")
      .def_readonly("min_spacing", &AttachResult::min_spacing, "minimum distance between robots, m")
      .def_readonly("fix_tip", &AttachResult::fix_tip, "the last robot fixed at x = L")
      .def_readonly("modes", &AttachResult::modes, "modes m of the measure")
      .def_readonly("system", &AttachResult::system,
                    "magmas.System: the input system with its k robots at `positions` (None if failed)")
      .def("__repr__", [](const AttachResult& r) {
        std::string pos;
        for (Eigen::Index i = 0; i < r.positions.size(); ++i) pos += (i ? ", " : "") + std::to_string(r.positions(i));
        return "<magmas.AttachResult " + r.status + " positions=[" + pos + "] measure=" + std::to_string(r.measure) + ">";
      });

  m.def("attach", &attach, py::arg("system"), py::arg("k"), py::kw_only(), py::arg("masses") = py::none(),
        py::arg("modes") = py::none(), py::arg("x_min") = 0.25, py::arg("min_spacing") = 0.3, py::arg("fix_tip") = false,
        py::arg("measure") = "gain", py::arg("horizon") = 0.0, py::arg("global_algorithm") = "DIRECT_L",
        py::arg("local_algorithm") = "COBYLA", py::arg("evaluations") = 0, py::arg("local_evaluations") = 600,
        py::arg("local_xtol") = 1e-9, py::arg("seed") = 20240611u,
        R"doc(
Attachment design (`magmas attach`): where k aerial robots should hold `system`'s load.

Maximises the attachment measure (measure='gain': the worst mode's input gain
min_i sum_r phi_i(x_r)^2, 1/kg, the modes recomputed with the robots' masses; 'gramian': the
Gramian's least eigenvalue, horizon `horizon` s, 0: automatic) over positions
x_min <= x_1 < ... < x_k <= L (m from the clamp), x_{r+1} - x_r >= min_spacing (m), optionally
the last robot fixed at the tip (fix_tip). NLopt: a global stage (global_algorithm DIRECT_L, CRS2
or MLSL, `evaluations` evaluations, 0: 200 n^1.5 for n free robots; `seed` for the randomised
ones), then local polishing (local_algorithm COBYLA, BOBYQA or NONE, at most
`local_evaluations`, relative tolerance `local_xtol`).
masses: kg, one value for all or one per robot from the clamp outwards; default: the system's
robots (when it has exactly k), else its first robot's mass for every robot.
modes: default the system's load modes.
Returns an AttachResult; a failed search is a status, not an exception. Bad or infeasible
arguments raise ValueError naming them.)doc");
}

}  // namespace magmas::python

#pragma once
/// \file attach_study.hpp
/// Attachment design: where k aerial robots should hold the load (Theorem 1's design
/// condition turned into a design tool, the paper's future work, Fig. 1); what
/// `magmas attach` runs. magmas/design/attachment_design.hpp holds the search,
/// magmas/control/attachment_measure.hpp the measure (the worst mode's input gain, with the
/// modes recomputed for the robots' masses).
///
/// Steps: (1) the load and its modes from the system config; (2) the problem from the
/// options (k robots, masses, range, spacing, fixed tip); (3) the NLopt search (global, then
/// local polishing); (4) the attached system: the input system file (arm, load, gains) with
/// the k robots at the optimum; (5) the report (attach.json's keys); with out_dir:
/// out_dir/attach.json, out_dir/system.yaml (the attached system, io::write_system_file:
/// every verb loads it with --config) and, if figures, for k = 1, out_dir/attach_measure.png (the measure and each mode's gain over x, the
/// mode nodes and the optimum marked); for k = 2, out_dir/attach_map.png (the measure over
/// (x1, x2), the optimum marked). Data files and gnuplot scripts are kept beside the figures.
/// Units: SI (m, kg); the measure in 1/kg.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/design/attachment_design.hpp"

namespace magmas::studies {

struct AttachOptions {
  int robots = 0;             ///< k, number of aerial robots (1..12)
  /// "M1,..." robot masses in kg from the clamp outwards (one value: all); empty: the
  /// config's robots (exactly k of them), else the config's first robot's mass for every robot.
  std::string masses;
  int modes = -1;             ///< modes m of the measure; < 0: the config's load.modes
  double x_min = 0.25;        ///< m, lowest allowed position from the clamp
  double min_spacing = 0.3;   ///< m, minimum distance between robots
  bool fix_tip = false;       ///< the last robot fixed at the tip x = L
  std::string measure = "gain";  ///< gain (worst mode's input gain) or gramian
  double horizon = 0.0;       ///< s, Gramian horizon (measure gramian; 0: automatic)
  design::SearchOptions search;  ///< the NLopt search (global, local algorithm, budgets)
  int profile_samples = 401;  ///< k = 1 figure: positions (>= 2)
  int map_samples = 81;       ///< k = 2 figure: grid points per axis (>= 2)
  std::string out_dir;        ///< attach.json, system.yaml and the figures; empty: write nothing
  bool figures = true;        ///< with out_dir: the k = 1 / k = 2 figures (gnuplot)
  std::string load_file;      ///< the --load file applied to the config (reported; empty: none)
  std::function<void(const std::string&)> progress;  ///< progress lines (stderr in the CLI)

  /// The checks on the options alone: robots in 1..12, modes (if given) in 1..30, measure
  /// gain or gramian, the sample counts; messages name the CLI's flags.
  [[nodiscard]] ValidationError validate() const;
};

struct AttachResult {
  design::AttachmentProblem problem;  ///< as solved
  design::AttachmentProblem plotted;  ///< as drawn: [x_min, L] without the fixed tip
  design::AttachmentDesign design;
  /// The input system file with the robots at the optimum: the k robots with their masses
  /// (from the clamp outwards; thrust limits those of the config's robot whose mass they
  /// have, or the system file's defaults for --masses), everything else unchanged.
  io::SystemFile system;
  design::MeasureProfile profile;     ///< k = 1: the measure over x and the mode nodes
  double search_time = 0.0;           ///< s, wall time of the search
  nlohmann::json report;              ///< attach.json content
  std::vector<std::string> files;     ///< everything written
};

/// The design problem of `config` and `options` (step 2: the load, its modes, the robots' masses
/// as AttachOptions::masses says, the bounds and the measure), validated (InputError).
design::AttachmentProblem attach_problem(const SystemConfig& config, const AttachOptions& options);

/// The input system file with the design's robots (step 4): robot r (from the clamp outwards) is
/// the config's robot r when the masses are the config's k robots', a copy of the config's first
/// robot when they are its mass, else a new robot of mass M with the system file's default limits;
/// at design.positions[r]. Validated.
io::SystemFile attached_system(const io::SystemFile& input, const AttachOptions& options,
                               const design::AttachmentProblem& problem, const design::AttachmentDesign& design);

/// Runs the design on `input`'s load (its gains go unchanged into the attached system).
/// Throws InputError on invalid options, a config without modes or robot masses, an
/// infeasible problem (AttachmentProblem::validate), or an unwritable out_dir;
/// std::runtime_error when the search fails.
AttachResult run_attach(const io::SystemFile& input, const AttachOptions& options);

/// The human report of a result (stdout).
void print_attach_report(const AttachResult& r, const AttachOptions& options, const SystemConfig& config);

}  // namespace magmas::studies

#pragma once
/// \file load_file.hpp
/// A load file: the `load:` block of a system file on its own, e.g. the load identified by
/// `magmas identify --out DIR` (DIR/load.yaml). Every verb that takes `--config` takes one
/// with `--load FILE`: it replaces the config's load.length, load.EI, load.rhoA and
/// load.damping_ratio; load.modes and load.clamp_angle stay the config's (as do the arm, the
/// aerial robots and the gains). Schema (SI units; keys as in the system file, README.md
/// "Configuration"):
///
///   load:                       required
///     length: L                 m, > 0
///     EI: v                     N m^2, > 0
///     rhoA: v                   kg/m, > 0
///     damping_ratio: z          one value (a scalar: every mode's) or a list, one per mode
///                               from mode 1, >= 0; applied to a config with m modes: the
///                               first m values (the list must have at least m)
///     modes: K                  optional: how many damping ratios the list holds (checked)
///     clamp_angle: a            optional, checked, NOT applied (so that the block is a
///                               complete `load:` block of a system file)
///   identification:             optional, where the values came from; read, never applied
///     tool, status              text
///     sources: [{file: text, tip_mass: kg, tip_position: m}, ...]
///     EI_sigma, rhoA_sigma      1-sigma, N m^2, kg/m
///     correlation               of (ln EI, ln rhoA)
///     damping_ratio_sigma       one per damping ratio
///     chi2, dof                 of the fit
///
/// Every error is an InputError naming the file, line, key, the value and what was expected
/// (input_file.hpp); unknown keys have a did-you-mean.
#include <optional>
#include <string>
#include <vector>

#include "magmas/model/system_config.hpp"

namespace magmas::io {

/// One measurement behind an identified load.
struct LoadSource {
  std::string file;           ///< a record file, or "frequencies F1,F2,..."
  double tip_mass = 0.0;      ///< kg, the known point mass of that test (0: bare)
  double tip_position = 0.0;  ///< m from the clamp
};

/// Where an identified load came from (the file's `identification:` block): metadata only.
struct LoadIdentification {
  std::string tool;    ///< e.g. "magmas identify"
  std::string status;  ///< identify's status: ok or warning
  std::vector<LoadSource> sources;
  std::optional<double> EI_sigma, rhoA_sigma, correlation, chi2;
  std::optional<int> dof;
  std::vector<double> damping_ratio_sigma;  ///< one per damping ratio, or empty
};

struct LoadFile {
  double length = 0.0;                ///< m
  double EI = 0.0;                    ///< N m^2
  double rhoA = 0.0;                  ///< kg/m
  std::vector<double> damping_ratio;  ///< as written: one per mode from mode 1, or the one value
  bool damping_for_every_mode = false;  ///< the file gave one value (a scalar): every mode's
  std::optional<int> modes;           ///< the number of damping ratios, if the file says
  std::optional<double> clamp_angle;  ///< if the file has one (never applied)
  std::optional<LoadIdentification> identification;
  std::string source;  ///< the file (as the user gave it), or the label of a text
  /// "FILE:LINE: key `load.length`" and "... `load.damping_ratio`": the places named by
  /// apply_load_file's errors (set by the readers; empty for a struct built in code).
  std::string length_place, damping_place;
};

/// Reads a load file (schema above). Throws InputError at the first problem.
LoadFile load_load_file(const std::string& path);
/// The same from YAML text (`source` names it in messages).
LoadFile parse_load_file(const std::string& text, const std::string& source = "<string>");

/// Replaces `system`'s load length, EI, rhoA and damping ratios by the file's (modes and
/// clamp angle kept) and validates the result. Throws InputError naming the load file's key
/// when the file has fewer damping ratios than `system` has modes, or when the new length is
/// shorter than an aerial robot's position.
void apply_load_file(SystemConfig& system, const LoadFile& file);

/// The file's text (comment header, `load:`, `identification:` when set): every number in
/// its shortest form that reads back exactly. `clamp_angle` is written as given, or as a
/// placeholder 0 marked "not identified" when unset, so that the block is complete.
std::string load_file_text(const LoadFile& file);
/// Writes load_file_text(file) to `path` atomically (temporary file, then rename).
void write_load_file(const std::string& path, const LoadFile& file);

}  // namespace magmas::io

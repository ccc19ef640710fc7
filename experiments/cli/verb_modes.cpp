// `magmas modes`: the load's modal model (paper Sec. III-A, eqs. (2)-(8)).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/beam/modal_beam.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/system_file.hpp"

namespace magmas::cli {

namespace {

struct ModesOptions {
  SystemInput input;
  int modes = -1;
  double EI = 0.0, rhoA = 0.0, length = 0.0;
  std::vector<std::string> masses;
  bool json = false;
};

PointMass parse_mass(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos)
    throw InputError("--mass: expected POSITION:MASS (m:kg), e.g. 2.5:1.0, found '" + text + "'");
  const auto v = parse_number_list("--mass", text.substr(0, colon) + "," + text.substr(colon + 1));
  return {v[0], v[1]};
}

void run_modes(const ModesOptions& o) {
  BeamProperties beam;
  std::vector<PointMass> masses;
  int modes = o.modes;
  std::string source;
  const bool beam_flags = o.EI > 0 || o.rhoA > 0 || o.length > 0 || !o.masses.empty();
  std::optional<SystemConfig> config;
  if (!o.input.config.empty() || !o.input.load.empty() || !beam_flags) {
    if (beam_flags) throw InputError("--config/--load cannot be combined with --EI/--rhoA/--length/--mass");
    const std::string path = o.input.config_path();
    const SystemConfig& c = config.emplace(o.input.read().system);
    beam = {c.load.length, c.load.EI, c.load.rhoA};
    for (const auto& r : c.aerial_robots) masses.push_back({r.position, r.mass});
    if (modes < 0) modes = c.load.modes;
    source = path;
  } else {
    if (o.EI <= 0 || o.rhoA <= 0 || o.length <= 0)
      throw InputError("without --config, give --EI V (N m^2), --rhoA V (kg/m) and --length V (m), all positive");
    beam = {o.length, o.EI, o.rhoA};
    for (const auto& m : o.masses) {
      masses.push_back(parse_mass(m));
      const PointMass& p = masses.back();
      if (!(p.position > 0.0 && p.position <= o.length && p.mass > 0.0))
        throw InputError("--mass " + m + ": expected a position in (0, --length = " + format_number(o.length) +
                         "] m and a mass > 0 kg");
      // Refused rather than merged, as the system file refuses two robots at one position: two
      // masses at one point are one mass, and a merge would hide a typo.
      for (std::size_t j = 0; j + 1 < masses.size(); ++j)
        if (std::abs(masses[j].position - p.position) < 1e-9 * o.length)
          throw InputError("--mass " + m + ": two point masses at one position (" + format_number(p.position) +
                           " m): --mass " + o.masses[j] + " is there already (give their sum as one mass)");
    }
    if (modes < 0) modes = 5;
    source = "flags";
  }
  const ModalBeam b = ModalBeam::build(beam, masses, modes);
  const Eigen::VectorXd f = b.frequencies_hz();
  const Eigen::VectorXd phi_tip = b.shape_row(beam.length);
  Eigen::MatrixXd phi_at(b.modes(), b.masses().size());
  for (std::size_t j = 0; j < b.masses().size(); ++j) phi_at.col(j) = b.shape_row(b.masses()[j].position);

  if (o.json) {
    json j;
    j["source"] = source;
    o.input.annotate(j);
    j["method"] = b.method() == ModalMethod::kAnalyticTipMass ? "analytic_tip_mass" : "transfer_matrix";
    j["length"] = beam.length;
    j["EI"] = beam.EI;
    j["rhoA"] = beam.rhoA;
    j["masses"] = json::array();
    for (const auto& m : b.masses()) j["masses"].push_back({{"position", m.position}, {"mass", m.mass}});
    j["frequencies_hz"] = to_json(f);
    j["omega_rad_s"] = to_json(b.omega());
    j["beta"] = to_json(b.beta());
    j["phi_tip"] = to_json(phi_tip);
    j["phi_at_masses"] = to_json(phi_at);  // one row (list) per mode
    j["modal_mass"] = to_json(b.modal_mass());
    j["modal_stiffness"] = to_json(b.modal_stiffness());
    print_json(j);
    return;
  }
  if (config) print_load_note(o.input, *config);
  std::printf("Modal model of the load (%s): L = %g m, EI = %g N m^2, rhoA = %g kg/m\n", source.c_str(),
              beam.length, beam.EI, beam.rhoA);
  if (b.masses().empty()) std::printf("no point masses (bare clamped-free beam)\n");
  for (const auto& m : b.masses()) std::printf("point mass %g kg at x = %g m\n", m.mass, m.position);
  std::printf("\n%4s %12s %12s %14s %12s", "mode", "beta (1/m)", "beta L", "frequency (Hz)", "phi(L)");
  for (std::size_t j = 0; j < b.masses().size(); ++j) std::printf("  phi(x_%zu)", j + 1);
  std::printf("\n");
  for (int i = 0; i < b.modes(); ++i) {
    std::printf("%4d %12.6f %12.6f %14.6f %12.6f", i + 1, b.beta()[i], b.beta()[i] * beam.length, f[i],
                phi_tip[i]);
    for (Eigen::Index j = 0; j < phi_at.cols(); ++j) std::printf(" %10.6f", phi_at(i, j));
    std::printf("\n");
  }
  std::printf("\nShapes are mass-normalised: rhoA int phi^2 + sum m_k phi(x_k)^2 = 1, phi_i(L) > 0.\n");
}

}  // namespace

void add_modes_verb(CLI::App& app) {
  auto o = std::make_shared<ModesOptions>();
  CLI::App* cmd = app.add_subcommand("modes", "Natural frequencies and mode shapes of the flexible load");
  add_system_options(cmd, o->input, "System file (YAML); its load and aerial robots define the beam (default: experiments/configs/paper.yaml unless --EI/--rhoA/--length are given)");
  cmd->add_option("--modes", o->modes, "Number of modes (default: the config's load.modes, or 5)")
      ->check(CLI::Range(0, 30));
  cmd->add_option("--EI", o->EI, "Bending stiffness, N m^2 (without --config)")->check(positive_number("N m^2"));
  cmd->add_option("--rhoA", o->rhoA, "Linear density, kg/m (without --config)")->check(positive_number("kg/m"));
  cmd->add_option("--length", o->length, "Length, m (without --config)")->check(positive_number("m"));
  cmd->add_option("--mass", o->masses, "Point mass POSITION:MASS in m:kg (repeatable, without --config)");
  cmd->add_flag("--json", o->json, "Print one JSON object instead of a table");
  cmd->callback([o]() { run_modes(*o); });
}

}  // namespace magmas::cli

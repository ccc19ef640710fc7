// magmas — command-line tool of the MAGMaS toolkit. See README.md.
#include <iostream>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/core/error.hpp"

int main(int argc, char** argv) {
  magmas::cli::set_command_line(argc, argv);  // shown by the reports (studies/report.hpp)
  CLI::App app{"magmas: model, control, plan and identify aerial-ground co-manipulation of flexible loads (MAGMaS)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "magmas 0.1.0");
  magmas::cli::add_modes_verb(app);
  magmas::cli::add_dynamics_verb(app);
  magmas::cli::add_simulate_verb(app);
  magmas::cli::add_paper_verb(app);
  magmas::cli::add_controllability_verb(app);
  magmas::cli::add_plan_verb(app);
  magmas::cli::add_attach_verb(app);
  magmas::cli::add_identify_verb(app);
  magmas::cli::add_bench_verb(app);
  magmas::cli::add_sweep_verb(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const magmas::InputError& e) {
    std::cerr << "magmas: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "magmas: failed: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}

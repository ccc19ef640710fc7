// magmas — command-line tool of the MAGMaS toolkit. See README.md.
#include <iostream>
#include <string>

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
    // --help and --version (exit code 0) print their text; every other parse error (unknown or
    // repeated flag, a value that is not a number or out of range, a missing required flag) is
    // bad input: one line, exit code 2.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string what = e.what();
    if (argc > 1 && argv[1][0] != '-' && app.get_subcommands().empty()) {  // `magmas nonsense`
      std::string verbs;
      for (const CLI::App* v : app.get_subcommands({})) verbs += (verbs.empty() ? "" : ", ") + v->get_name();
      what = std::string("unknown verb '") + argv[1] + "', expected one of: " + verbs;
    }
    for (char& c : what)
      if (c == '\n') c = ' ';
    std::cerr << "magmas: error: " << what << std::endl;
    return 2;
  } catch (const magmas::InputError& e) {
    std::cerr << "magmas: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "magmas: failed: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}

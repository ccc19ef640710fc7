#pragma once
/// \file verbs.hpp
/// Every `magmas` verb registers itself on the root app. Each verb: --help,
/// human output by default, --json for scripts; errors (magmas::InputError)
/// end with exit code 2 and one line naming the flag, file or key.
#include <CLI/CLI.hpp>

namespace magmas::cli {

void add_modes_verb(CLI::App& app);
void add_simulate_verb(CLI::App& app);
void add_dynamics_verb(CLI::App& app);
void add_paper_verb(CLI::App& app);
void add_controllability_verb(CLI::App& app);
void add_plan_verb(CLI::App& app);
void add_attach_verb(CLI::App& app);
void add_identify_verb(CLI::App& app);
void add_bench_verb(CLI::App& app);
void add_sweep_verb(CLI::App& app);

}  // namespace magmas::cli

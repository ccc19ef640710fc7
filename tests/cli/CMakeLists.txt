# The `magmas` command-line tool end to end: output contracts (--json keys), exit codes, errors.
magmas_add_test(test_cli SOURCES test_cli.cpp test_cli_battery.cpp test_cli_errors.cpp LIBS magmas::core nlohmann_json::nlohmann_json CLI)
# From a record to a controller: identify's load.yaml, --load on every verb, attach's system.yaml
# (read back with magmas::io), and experiments/pipeline.sh --small end to end.
magmas_add_test(test_cli_pipeline SOURCES test_load_option.cpp test_pipeline.cpp LIBS magmas::io
                nlohmann_json::nlohmann_json CLI)
# `magmas sweep` serially and under mpirun -np 2: rank invariance, resume after kill -9.
magmas_add_test(test_sweep_cli SOURCES test_sweep_cli.cpp LIBS nlohmann_json::nlohmann_json CLI)

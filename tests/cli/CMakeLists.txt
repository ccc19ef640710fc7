# The `magmas` command-line tool end to end: output contracts (--json keys), exit codes, errors.
magmas_add_test(test_cli SOURCES test_cli.cpp test_cli_battery.cpp LIBS magmas::core nlohmann_json::nlohmann_json CLI)
# From a record to a controller: identify's load.yaml, --load on every verb, attach's system.yaml
# (read back with magmas::io), and experiments/pipeline.sh --small end to end.
magmas_add_test(test_cli_pipeline SOURCES test_load_option.cpp test_pipeline.cpp LIBS magmas::io
                nlohmann_json::nlohmann_json CLI)

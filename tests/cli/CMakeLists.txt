# The `magmas` command-line tool end to end: output contracts (--json keys), exit codes, errors.
magmas_add_test(test_cli SOURCES test_cli.cpp test_cli_battery.cpp LIBS magmas::core nlohmann_json::nlohmann_json CLI)

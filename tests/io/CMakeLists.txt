# Tests of magmas::io (experiments/io): the system file (read and write), the load file, the
# vibration-record CSV, the task file's per-robot keys (the task file with the planner:
# tests/ocp/test_collocation_*) and the numeric tables a report reads back (table_file).
magmas_add_test(test_io SOURCES test_system_file.cpp test_record_file.cpp test_load_file.cpp test_task_file.cpp
  test_table_file.cpp LIBS magmas::io)

# magmas::io — every file format the toolkit reads, with one error convention (input_file.hpp):
# the system YAML (system_file, -> magmas::SystemConfig), the plan-task YAML (task_file,
# -> ocp::PlanTask), the vibration-record CSV (record_file, <-> identification::VibrationRecord) and
# the numeric CSV tables the toolkit writes and a report reads back (table_file: simulator logs).
# The libraries (core, ocp, identification) take these structs and never read a file.
#
# Not exported in the installed CMake package: it depends on magmas::ocp and
# magmas::identification, which are not exported either (their Ipopt, Ceres and FFTW would
# become find_dependency of every downstream user of magmas::core).
add_library(magmas_io input_file.cpp yaml_reader.cpp system_file.cpp task_file.cpp record_file.cpp table_file.cpp)
add_library(magmas::io ALIAS magmas_io)
set_target_properties(magmas_io PROPERTIES EXPORT_NAME io OUTPUT_NAME magmas_io)
target_include_directories(magmas_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(magmas_io PUBLIC magmas::core magmas::ocp magmas::identification yaml-cpp  # yaml_reader.hpp
                      PRIVATE $<BUILD_INTERFACE:magmas_warnings>)

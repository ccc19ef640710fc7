# magmas::config — YAML configuration files parsed and validated into magmas::SystemConfig.
# Kept out of magmas::core so that the core depends on Eigen only.
add_library(magmas_config yaml_reader.cpp yaml_config.cpp)
add_library(magmas::config ALIAS magmas_config)
set_target_properties(magmas_config PROPERTIES EXPORT_NAME config OUTPUT_NAME magmas_config)
target_include_directories(magmas_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(magmas_config PUBLIC magmas_core PRIVATE yaml-cpp $<BUILD_INTERFACE:magmas_warnings>)
install(TARGETS magmas_config EXPORT magmasTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

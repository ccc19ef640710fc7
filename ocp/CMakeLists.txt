# magmas::ocp — optimal control on top of magmas::core: direct collocation of the flexible
# MAGMaS dynamics solved by Ipopt (collocation_*), and linear MPC (mpc_*, engineer "control").
# Depends on Ipopt (MUMPS only), which is why it is a layer of its own and not part of lib/.
#
# Not exported in the installed CMake package (no install(TARGETS ... EXPORT)): exporting it
# would force cmake/magmasConfig.cmake.in to find_dependency(PkgConfig) + pkg_check_modules(ipopt)
# for every downstream user of magmas::core. Build-tree users (the CLI, tests) link it directly.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

file(GLOB MAGMAS_OCP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT MAGMAS_OCP_SOURCES)
  return()  # nothing to build yet
endif()
add_library(magmas_ocp ${MAGMAS_OCP_SOURCES})
add_library(magmas::ocp ALIAS magmas_ocp)
set_target_properties(magmas_ocp PROPERTIES EXPORT_NAME ocp OUTPUT_NAME magmas_ocp)
target_include_directories(magmas_ocp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(magmas_ocp PUBLIC magmas::core PkgConfig::IPOPT
                      PRIVATE $<BUILD_INTERFACE:magmas_warnings>)

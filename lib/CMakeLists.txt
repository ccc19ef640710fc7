# magmas::core — modal beam models, the MAGMaS model, simulator, controllers,
# controllability, design measures. Depends on Eigen and header-only Boost.Math only.
file(GLOB_RECURSE MAGMAS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)  # src/<layer>/*.cpp
add_library(magmas_core ${MAGMAS_CORE_SOURCES})
add_library(magmas::core ALIAS magmas_core)
set_target_properties(magmas_core PROPERTIES EXPORT_NAME core OUTPUT_NAME magmas_core)
target_include_directories(magmas_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(magmas_core PUBLIC Eigen3::Eigen Boost::headers PRIVATE $<BUILD_INTERFACE:magmas_warnings>)

install(TARGETS magmas_core EXPORT magmasTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_subdirectory(design)

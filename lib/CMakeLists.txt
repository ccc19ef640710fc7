# magmas::core — modal beam models, the MAGMaS model, simulator, controllers,
# controllability, design measures. Depends on Eigen and header-only Boost.Math, and PRIVATELY on
# SLICOT (Fortran 77 numerical linear algebra, like LAPACK: the Riccati, Lyapunov and staircase
# routines of magmas/control/slicot.hpp). Private: no SLICOT type or header is in magmas' API, so
# users of magmas::core compile against Eigen alone (docs/architecture.md, the table of layers).
# Debian's libslicot-dev ships no CMake or pkg-config file: the library by find_library, its
# LAPACK/BLAS by find_package(LAPACK), and the gfortran runtime it was compiled with.
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED DOC "SLICOT (Debian libslicot-dev; scripts/setup.sh)")
find_package(LAPACK REQUIRED)  # also finds BLAS
find_library(GFORTRAN_LIBRARY NAMES gfortran libgfortran.so.5 REQUIRED DOC "the gfortran runtime of SLICOT")
file(GLOB_RECURSE MAGMAS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)  # src/<layer>/*.cpp
add_library(magmas_core ${MAGMAS_CORE_SOURCES})
add_library(magmas::core ALIAS magmas_core)
set_target_properties(magmas_core PROPERTIES EXPORT_NAME core OUTPUT_NAME magmas_core)
target_include_directories(magmas_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(magmas_core PUBLIC Eigen3::Eigen Boost::headers
                      PRIVATE $<BUILD_INTERFACE:magmas_warnings> ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES}
                              ${GFORTRAN_LIBRARY})

install(TARGETS magmas_core EXPORT magmasTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_subdirectory(design)

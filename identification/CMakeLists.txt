# magmas::identification — EI and rhoA of a load from vibration records (FFTW spectra,
# Ceres fit against lib's ModalBeam). Ceres and FFTW stay private to this layer's .cpp files.
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(Ceres 2.1 REQUIRED CONFIG)

file(GLOB MAGMAS_IDENTIFICATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(magmas_identification ${MAGMAS_IDENTIFICATION_SOURCES})
add_library(magmas::identification ALIAS magmas_identification)
set_target_properties(magmas_identification PROPERTIES EXPORT_NAME identification
                      OUTPUT_NAME magmas_identification)
target_include_directories(magmas_identification PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(magmas_identification
  PUBLIC magmas::core
  PRIVATE PkgConfig::FFTW3 Ceres::ceres $<BUILD_INTERFACE:magmas_warnings>)

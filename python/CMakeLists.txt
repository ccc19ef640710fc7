# The Python module `magmas` (pybind11): python/magmas/ (the package's pure-Python part) and
# python/src/ (the compiled extension magmas._magmas). Built by the README's build into
# build/python/magmas/, so that `PYTHONPATH=build/python /usr/bin/python3 -c "import magmas"` works,
# and installed by `cmake --install` into MAGMAS_PYTHON_INSTALL_DIR.
#
# Interpreter: Debian's /usr/bin/python3 (python3-numpy, python3-pytest, python3-matplotlib are
# its packages). Another python3 earlier on PATH (pyenv, conda) may lack numpy or be another
# version than the extension is built for, so CMake is pointed at Debian's explicitly; pass
# -DPython_EXECUTABLE=... to build for another interpreter (it needs numpy and pybind11 2.10).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter the Python module is built for")
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "The Python module needs Debian's python3-dev and pybind11-dev (bash scripts/setup.sh "
                      "installs them), or configure with -DMAGMAS_BUILD_PYTHON=OFF to build without it.")
endif()

file(GLOB MAGMAS_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (it doubles the link time of this one target and
# buys nothing measurable: the time is spent in the static libraries, compiled without LTO).
pybind11_add_module(magmas_python MODULE NO_EXTRAS ${MAGMAS_PYTHON_SOURCES})
set_target_properties(magmas_python PROPERTIES OUTPUT_NAME _magmas
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/magmas)
target_include_directories(magmas_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(magmas_python PRIVATE magmas_studies magmas::core magmas::io magmas_ocp
                      magmas_identification magmas_design magmas_warnings)
target_compile_definitions(magmas_python PRIVATE MAGMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           MAGMAS_SHARE_DIR="${CMAKE_INSTALL_FULL_DATADIR}/magmas" MAGMAS_VERSION="${PROJECT_VERSION}")

# The pure-Python part of the package, copied beside the extension (re-copied when it changes).
file(GLOB MAGMAS_PYTHON_PACKAGE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/magmas/*.py)
foreach(f ${MAGMAS_PYTHON_PACKAGE})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/magmas/${name} COPYONLY)
endforeach()

# Installed where Debian's python3 looks for local packages (/usr/local/lib/python3.11/dist-packages
# with the default prefix /usr/local); another prefix needs PYTHONPATH=<prefix>/<this dir>.
set(MAGMAS_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python package (relative: to the prefix)")
install(TARGETS magmas_python LIBRARY DESTINATION ${MAGMAS_PYTHON_INSTALL_DIR}/magmas)
install(FILES ${MAGMAS_PYTHON_PACKAGE} DESTINATION ${MAGMAS_PYTHON_INSTALL_DIR}/magmas)

# The pytest suite: one CTest test per file, so that ctest -j runs them in parallel.
if(MAGMAS_BUILD_TESTS)
  file(GLOB MAGMAS_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${MAGMAS_PYTHON_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python.${name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(python.${name} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MAGMAS_BUILD_DIR=${CMAKE_BINARY_DIR};MPLBACKEND=Agg")
  endforeach()
endif()

# Tests and benchmarks of the planar MAGMaS model (lib/include/magmas/model).
magmas_add_test(test_magmas_model SOURCES test_magmas_model.cpp test_magmas_model_reference.cpp LIBS magmas::core)

# ceres::Jet through the same templated dynamics (tests may link Ceres; lib may not).
find_package(Ceres 2.1 QUIET CONFIG)
if(Ceres_FOUND)
  magmas_add_test(test_magmas_model_jet SOURCES test_magmas_model_jet.cpp LIBS magmas::core Ceres::ceres)
endif()

magmas_add_benchmark(bench_dynamics SOURCES bench_dynamics.cpp LIBS magmas::core)

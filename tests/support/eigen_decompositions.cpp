// The one instantiation of the Eigen decompositions declared in eigen_decompositions.hpp.
#define MAGMAS_TEST_EIGEN_INSTANTIATE
#include "support/eigen_decompositions.hpp"

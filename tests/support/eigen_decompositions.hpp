#pragma once
/// \file eigen_decompositions.hpp
/// Build time: explicit instantiation declarations of the dense Eigen decompositions that
/// several tests use on Eigen::MatrixXd. Every test includes this header through the tests'
/// precompiled header (tests/CMakeLists.txt), so a test compiles calls into them instead of
/// instantiating them again; eigen_decompositions.cpp (library magmas_test_eigen, linked
/// into every test) holds the one instantiation. Measured: tests/control/test_riccati.cpp,
/// 40 s -> 25 s of CPU at -O1. Behaviour is unchanged (the same Eigen code, compiled once).
///
/// Only non-template members are covered by `extern template class`; compute() is a member
/// template of the eigen-solvers, so its MatrixXd-argument specialisation is declared too
/// (a call with an expression argument, e.g. SelfAdjointEigenSolver(M + M.transpose()),
/// still instantiates its own compute(), which is correct, only not cheaper).
#include <Eigen/Dense>

#ifdef MAGMAS_TEST_EIGEN_INSTANTIATE
#define MAGMAS_TEST_EIGEN_TEMPLATE template
#else
#define MAGMAS_TEST_EIGEN_TEMPLATE extern template
#endif

MAGMAS_TEST_EIGEN_TEMPLATE class Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>;
MAGMAS_TEST_EIGEN_TEMPLATE Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>&
Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>::compute(const Eigen::EigenBase<Eigen::MatrixXd>&, int);
MAGMAS_TEST_EIGEN_TEMPLATE class Eigen::EigenSolver<Eigen::MatrixXd>;
MAGMAS_TEST_EIGEN_TEMPLATE Eigen::EigenSolver<Eigen::MatrixXd>&
Eigen::EigenSolver<Eigen::MatrixXd>::compute(const Eigen::EigenBase<Eigen::MatrixXd>&, bool);
MAGMAS_TEST_EIGEN_TEMPLATE class Eigen::RealSchur<Eigen::MatrixXd>;
MAGMAS_TEST_EIGEN_TEMPLATE class Eigen::HessenbergDecomposition<Eigen::MatrixXd>;
MAGMAS_TEST_EIGEN_TEMPLATE class Eigen::FullPivLU<Eigen::MatrixXd>;

#undef MAGMAS_TEST_EIGEN_TEMPLATE

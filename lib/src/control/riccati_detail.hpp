#pragma once
/// \file riccati_detail.hpp
/// Private to lib/src: helpers shared by the translation units of magmas/control/riccati.hpp.
/// The Riccati routines are split over units (riccati.cpp: LQR, DARE, residuals; lyapunov.cpp:
/// the Lyapunov solver over SLICOT's SB03MD; stabilisability.cpp: the PBH test with its complex
/// SVD; slicot.cpp: the SLICOT layer) so that the heavy Eigen decompositions compile in parallel;
/// each decomposition is instantiated in exactly one of them (eigenvalues() below is defined
/// in control_riccati.cpp and reused, so that EigenSolver<MatrixXd> is compiled once).
#include <Eigen/Core>
#include <complex>
#include <limits>
#include <sstream>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::control::detail {

inline constexpr double kEps = std::numeric_limits<double>::epsilon();

/// `z` as "re + im i" (or "re - im i"), 6 significant digits each.
inline std::string format_complex(std::complex<double> z) {
  std::ostringstream os;
  os.precision(6);
  os << z.real() << (z.imag() < 0 ? " - " : " + ") << std::abs(z.imag()) << "i";
  return os.str();
}

inline std::string dims(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

/// Throws NumericalError("where: what") unless `ok`.
inline void require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw NumericalError(where + ": " + what);
}

/// Eigenvalues of a real square matrix M (n x n), dim n, by Eigen::EigenSolver (real Schur).
Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& M);

}  // namespace magmas::control::detail

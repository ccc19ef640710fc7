#pragma once
/// \file qp_checks.hpp
/// Argument checks shared by the QP layer's sources (internal): a failed precondition of a
/// numerical routine throws NumericalError with the message; dims() names a matrix's size.
#include <Eigen/Core>
#include <string>

#include "magmas/core/error.hpp"

namespace magmas::ocp::detail {

inline void require(bool ok, const std::string& what) {
  if (!ok) throw NumericalError(what);
}

/// "rows x cols" of `a`, for messages.
inline std::string dims(const Eigen::MatrixXd& a) { return std::to_string(a.rows()) + "x" + std::to_string(a.cols()); }

}  // namespace magmas::ocp::detail

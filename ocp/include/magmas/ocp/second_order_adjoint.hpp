#pragma once
/// \file second_order_adjoint.hpp
/// Exact Hessian of a weighted sum of outputs, H = d^2 (w^T F) / dz^2, by a
/// taped second-order adjoint ("forward-over-reverse", Griewank & Walther,
/// Evaluating Derivatives, 2nd ed. 2008, Sec. 5.3 and 4.4, "second-order adjoints").
///
/// Why not nested forward AD (AutoDiffScalar<AutoDiffScalar>): forward-over-
/// forward carries the full nz x nz Hessian of EVERY intermediate quantity,
/// about nz^2 flops per operation (nz = 15 for the MAGMaS point: ~1700 flops a
/// multiply, 450 us a point). The transcription only needs the Hessian of ONE
/// scalar, the weighted sum w^T F of the outputs (the multipliers contract it),
/// and reverse mode gets a scalar's gradient in a few times the cost of its
/// value. With a tangent of nz directions carried along, the reverse sweep
/// yields the derivative of that gradient, the Hessian, in O(nz) flops per
/// operation (about 10x less here; see tests/ocp/bench_collocation.cpp).
///
/// How:
///  1. record: run the functor on AdjointScalar. Each operation y = phi(a, b)
///     on variables appends one node with its argument indices and its local
///     first and second partials (phi_a, phi_b, phi_aa, phi_ab, phi_bb).
///     Constants (double literals, model data) carry index -1 and never reach
///     the tape.
///  2. forward sweep: tangents t_i = dv_i/dz (nz-vectors), t_y = phi_a t_a + phi_b t_b
///     (this also gives the Jacobian rows of the outputs).
///  3. reverse sweep from abar(F_o) = w_o, with tangent adjoints adot = d abar / dz:
///         abar_a += phi_a abar_y
///         adot_a += phi_a adot_y + abar_y (phi_aa t_a + phi_ab t_b)   (and the same for b)
///     then H(i, :) = adot of input i (symmetric by construction up to rounding).
///
/// Contract of the recorded function: it must not branch on values (as for any
/// AD here, point_function.hpp); comparisons read values only. Only one tape is
/// recorded at a time per thread (the active tape is thread_local); an
/// operation on variables with no active tape, or with indices of an older
/// recording, throws std::logic_error (a programming error, never user input).
#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

namespace magmas::ocp {

/// One recorded operation: y = phi(v_a, v_b) (b = -1 for unary, a = -1 for an input).
struct AdjointNode {
  int a = -1, b = -1;
  double da = 0.0, db = 0.0, daa = 0.0, dab = 0.0, dbb = 0.0;
};

/// The recording of one evaluation. Reused across evaluations (no allocation
/// once it has grown to the function's size).
class AdjointTape {
 public:
  std::vector<AdjointNode> nodes;
  static AdjointTape*& active() {
    thread_local AdjointTape* tape = nullptr;
    return tape;
  }
};

/// Scalar that records onto the active AdjointTape. index() = -1: a constant.
class AdjointScalar {
 public:
  AdjointScalar() = default;
  AdjointScalar(double v) : v_(v) {}  // NOLINT: implicit, constants mix with variables
  AdjointScalar(int v) : v_(v) {}     // NOLINT

  double value() const { return v_; }
  int index() const { return i_; }

  /// A new independent variable (an input node) on the active tape.
  static AdjointScalar input(double v) { return make(v, AdjointNode{}); }

  // --- recording primitives ------------------------------------------------
  static AdjointScalar unary(double y, const AdjointScalar& a, double d, double dd) {
    if (a.i_ < 0) return AdjointScalar(y);
    check(a);
    return make(y, AdjointNode{a.i_, -1, d, 0.0, dd, 0.0, 0.0});
  }
  static AdjointScalar binary(double y, const AdjointScalar& a, const AdjointScalar& b, double da, double db,
                              double daa, double dab, double dbb) {
    if (a.i_ < 0) return unary(y, b, db, dbb);
    if (b.i_ < 0) return unary(y, a, da, daa);
    check(a);
    check(b);
    return make(y, AdjointNode{a.i_, b.i_, da, db, daa, dab, dbb});
  }

  AdjointScalar& operator+=(const AdjointScalar& o) { return *this = *this + o; }
  AdjointScalar& operator-=(const AdjointScalar& o) { return *this = *this - o; }
  AdjointScalar& operator*=(const AdjointScalar& o) { return *this = *this * o; }
  AdjointScalar& operator/=(const AdjointScalar& o) { return *this = *this / o; }

  friend AdjointScalar operator+(const AdjointScalar& a, const AdjointScalar& b) {
    return binary(a.v_ + b.v_, a, b, 1.0, 1.0, 0.0, 0.0, 0.0);
  }
  friend AdjointScalar operator-(const AdjointScalar& a, const AdjointScalar& b) {
    return binary(a.v_ - b.v_, a, b, 1.0, -1.0, 0.0, 0.0, 0.0);
  }
  friend AdjointScalar operator*(const AdjointScalar& a, const AdjointScalar& b) {
    return binary(a.v_ * b.v_, a, b, b.v_, a.v_, 0.0, 1.0, 0.0);
  }
  friend AdjointScalar operator/(const AdjointScalar& a, const AdjointScalar& b) {
    const double ib = 1.0 / b.v_, y = a.v_ * ib;
    return binary(y, a, b, ib, -y * ib, 0.0, -ib * ib, 2.0 * y * ib * ib);
  }
  friend AdjointScalar operator-(const AdjointScalar& a) { return unary(-a.v_, a, -1.0, 0.0); }
  friend AdjointScalar operator+(const AdjointScalar& a) { return a; }

  friend bool operator<(const AdjointScalar& a, const AdjointScalar& b) { return a.v_ < b.v_; }
  friend bool operator>(const AdjointScalar& a, const AdjointScalar& b) { return a.v_ > b.v_; }
  friend bool operator<=(const AdjointScalar& a, const AdjointScalar& b) { return a.v_ <= b.v_; }
  friend bool operator>=(const AdjointScalar& a, const AdjointScalar& b) { return a.v_ >= b.v_; }
  friend bool operator==(const AdjointScalar& a, const AdjointScalar& b) { return a.v_ == b.v_; }
  friend bool operator!=(const AdjointScalar& a, const AdjointScalar& b) { return a.v_ != b.v_; }

  friend AdjointScalar sin(const AdjointScalar& a) {
    const double s = std::sin(a.v_);
    return unary(s, a, std::cos(a.v_), -s);
  }
  friend AdjointScalar cos(const AdjointScalar& a) {
    const double c = std::cos(a.v_);
    return unary(c, a, -std::sin(a.v_), -c);
  }
  friend AdjointScalar sqrt(const AdjointScalar& a) {
    const double y = std::sqrt(a.v_), d = 0.5 / y;
    return unary(y, a, d, -d / (2.0 * a.v_));
  }
  friend AdjointScalar exp(const AdjointScalar& a) {
    const double y = std::exp(a.v_);
    return unary(y, a, y, y);
  }
  friend AdjointScalar log(const AdjointScalar& a) {
    const double ia = 1.0 / a.v_;
    return unary(std::log(a.v_), a, ia, -ia * ia);
  }
  friend AdjointScalar abs(const AdjointScalar& a) { return a.v_ < 0.0 ? -a : a; }
  /// atan2(y, x): d/dy = x/r2, d/dx = -y/r2, d2/dy2 = -2xy/r2^2, d2/dx2 = 2xy/r2^2, d2/dydx = (y^2 - x^2)/r2^2.
  friend AdjointScalar atan2(const AdjointScalar& y, const AdjointScalar& x) {
    const double r2 = x.v_ * x.v_ + y.v_ * y.v_, i2 = 1.0 / (r2 * r2), xy = 2.0 * x.v_ * y.v_;
    return binary(std::atan2(y.v_, x.v_), y, x, x.v_ / r2, -y.v_ / r2, -xy * i2, (y.v_ * y.v_ - x.v_ * x.v_) * i2,
                  xy * i2);
  }

 private:
  static AdjointScalar make(double y, const AdjointNode& node) {
    AdjointTape* t = AdjointTape::active();
    if (t == nullptr) throw std::logic_error("AdjointScalar: an operation on variables with no active tape");
    AdjointScalar r(y);
    r.i_ = static_cast<int>(t->nodes.size());
    t->nodes.push_back(node);
    return r;
  }
  static void check(const AdjointScalar& a) {
    const AdjointTape* t = AdjointTape::active();
    if (t == nullptr || a.i_ >= static_cast<int>(t->nodes.size()))
      throw std::logic_error("AdjointScalar: a variable of another recording");
  }
  double v_ = 0.0;
  int i_ = -1;
};

/// The recording of one function of nz inputs (nodes 0..nz-1 of its tape).
/// Reused across evaluations (no allocation once the tape has grown).
class AdjointRecording {
 public:
  /// Records `fn()` with z (dim nz) as z_ad(0..nz-1), the function's inputs
  /// (z_ad: any Eigen vector of AdjointScalar, sized nz by the caller).
  template <typename VecAD, typename Fn>
  void record(const double* z, int nz, VecAD& z_ad, Fn&& fn) {
    tape_.nodes.clear();
    nz_ = nz;
    AdjointTape*& active = AdjointTape::active();
    AdjointTape* previous = active;
    active = &tape_;
    try {
      for (int i = 0; i < nz; ++i) z_ad(i) = AdjointScalar::input(z[i]);
      fn();
    } catch (...) {
      active = previous;
      throw;
    }
    active = previous;
  }
  const AdjointTape& tape() const { return tape_; }
  int inputs() const { return nz_; }
  int size() const { return static_cast<int>(tape_.nodes.size()); }

 private:
  AdjointTape tape_;
  int nz_ = 0;
};

/// Sweeps of a recording: forward tangents t_i = dv_i/dz (Jacobian rows) and the
/// second-order adjoint (the Hessian of w^T F). Sizes are run-time: make(nz)
/// returns sweeps whose tangent vectors have a compile-time capacity P >= nz
/// (P in {4, 8, ..., 32, 40, 48, 56, 64}, then a heap vector beyond 64), the
/// entries nz..P-1 staying zero. So the arithmetic is that of fixed-size
/// vectors (unrolled, vectorised, no allocation once grown) at most
/// P/nz <= 4/3 times the flops of the exact size for nz >= 12 (nz = 15: 16/15), while
/// the size is chosen from the config at run time. One virtual call per sweep.
/// Cost per tape node: forward 1-2 axpys of length P; reverse 2-4 (see the file comment).
class AdjointSweeps {
 public:
  virtual ~AdjointSweeps() = default;
  /// Sweeps for a function of nz >= 1 inputs.
  static std::unique_ptr<AdjointSweeps> make(int nz);
  /// Tangent capacity P (>= nz; for the benchmark and tests).
  virtual int capacity() const = 0;
  /// Forward sweep of `rec` (its inputs() must be the nz of make()).
  virtual void forward(const AdjointRecording& rec) = 0;
  /// Rows o of J (nf x nz, column-major) = tangents of the nodes outputs[o]
  /// (-1: a constant output, a zero row). After forward().
  virtual void jacobian(const int* outputs, int nf, double* J) const = 0;
  /// H = d^2 (sum_o w_o v_{outputs[o]}) / dz^2 (nz x nz, column-major), by the
  /// reverse sweep from abar(outputs[o]) = w_o. After forward() of the same `rec`.
  virtual void hessian(const AdjointRecording& rec, const int* outputs, const double* w, int nf, double* H) = 0;
};

}  // namespace magmas::ocp

namespace Eigen {
template <>
struct NumTraits<magmas::ocp::AdjointScalar> : NumTraits<double> {
  using Real = magmas::ocp::AdjointScalar;
  using NonInteger = magmas::ocp::AdjointScalar;
  using Nested = magmas::ocp::AdjointScalar;
  using Literal = double;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = 1, AddCost = 3, MulCost = 3 };
};
}  // namespace Eigen

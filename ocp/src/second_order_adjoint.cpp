// Sweeps of the taped second-order adjoint (second_order_adjoint.hpp) for a
// run-time number of inputs, with fixed-capacity tangent vectors.
#include "magmas/ocp/second_order_adjoint.hpp"

#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

namespace magmas::ocp {

namespace {

// The sweeps' loops over the tape are compiled twice, for the baseline x86-64 and for
// x86-64-v3 (AVX2 + FMA), and the loader picks the one the CPU runs (GCC's function
// multiversioning): the build's flags stay portable while a tangent of 16 doubles takes
// 4 vector operations instead of 8. The loops work on raw rows of S doubles (S the
// capacity) so that the compiler vectorises them for each target (Eigen's own vector
// code is fixed by the build's flags). Measured per point (paper's size, nz = 15):
// README, "Plan", Speed.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define MAGMAS_SWEEP_TARGETS __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define MAGMAS_SWEEP_TARGETS
#endif

#define MAGMAS_SWEEP_INLINE inline __attribute__((always_inline))

/// Four doubles (GCC's vector extension: two SSE2 operations in the baseline code, one
/// AVX2 operation in the x86-64-v3 one).
typedef double V4 __attribute__((vector_size(32)));

/// o (+)= a x [+ b y [+ c z]] over a row (Terms of them; Add: accumulate, else assign).
/// P > 0: P entries in chunks of 4 (every fixed capacity is a multiple of 4); P = 0: S entries.
template <int P, bool Add, int Terms>
MAGMAS_SWEEP_INLINE void combine(double* o, double a, const double* x, double b, const double* y, double c,
                                 const double* z, int S) {
  if constexpr (P > 0) {
    static_assert(P % 4 == 0, "fixed tangent capacities are multiples of 4");
    for (int k = 0; k < P; k += 4) {  // loads and stores by memcpy: rows are not 32-byte aligned
      V4 r, v;
      std::memcpy(&v, x + k, sizeof v);
      r = a * v;
      if constexpr (Terms >= 2) {
        std::memcpy(&v, y + k, sizeof v);
        r += b * v;
      }
      if constexpr (Terms >= 3) {
        std::memcpy(&v, z + k, sizeof v);
        r += c * v;
      }
      if constexpr (Add) {
        std::memcpy(&v, o + k, sizeof v);
        r += v;
      }
      std::memcpy(o + k, &r, sizeof r);
    }
  } else {
    for (int k = 0; k < S; ++k) {
      double r = a * x[k];
      if constexpr (Terms >= 2) r += b * y[k];
      if constexpr (Terms >= 3) r += c * z[k];
      o[k] = Add ? o[k] + r : r;
    }
  }
}

/// Forward sweep: rows t[i*S..] = dv_i/dz, unit rows for the nz inputs.
template <int P>
MAGMAS_SWEEP_TARGETS void forward_sweep(const AdjointNode* nodes, int nn, int nz, int stride, double* t) {
  const int S = P > 0 ? P : stride;
  for (int i = 0; i < nz; ++i) {
    double* ti = t + static_cast<std::ptrdiff_t>(i) * S;
    for (int c = 0; c < S; ++c) ti[c] = 0.0;
    ti[i] = 1.0;
  }
  for (int i = nz; i < nn; ++i) {
    const AdjointNode& e = nodes[i];
    double* ti = t + static_cast<std::ptrdiff_t>(i) * S;
    const double* ta = t + static_cast<std::ptrdiff_t>(e.a) * S;
    if (e.b >= 0)
      combine<P, false, 2>(ti, e.da, ta, e.db, t + static_cast<std::ptrdiff_t>(e.b) * S, 0.0, nullptr, S);
    else
      combine<P, false, 1>(ti, e.da, ta, 0.0, nullptr, 0.0, nullptr, S);
  }
}

/// adot_k (+)= x da + ab (p ta + q tb) over a row: the first write to row k assigns
/// (live = 0: the row holds garbage), later ones add; terms with a zero factor are not formed.
template <int P, bool Add>
MAGMAS_SWEEP_INLINE void reverse_row(double* ak, const double* x, double da, double ap, const double* ta, double aq,
                                     const double* tb, bool curve, int S) {
  if (x != nullptr && curve)
    combine<P, Add, 3>(ak, da, x, ap, ta, aq, tb, S);
  else if (x != nullptr)
    combine<P, Add, 1>(ak, da, x, 0.0, nullptr, 0.0, nullptr, S);
  else
    combine<P, Add, 2>(ak, ap, ta, aq, tb, 0.0, nullptr, S);
}
template <int P>
MAGMAS_SWEEP_INLINE void reverse_update(double* ak, char& live, const double* x, double da, double ab, double p,
                                        const double* ta, double q, const double* tb, int S) {
  const bool curve = ab != 0.0 && (p != 0.0 || q != 0.0);
  if (x == nullptr && !curve) return;
  if (live) {
    reverse_row<P, true>(ak, x, da, ab * p, ta, ab * q, tb, curve, S);
  } else {
    reverse_row<P, false>(ak, x, da, ab * p, ta, ab * q, tb, curve, S);
    live = 1;
  }
}

/// Second-order adjoint sweep from abar (seeded with the weights): rows adot[i*S..] =
/// d abar_i / dz for the nodes that reach the weighted outputs (live[i] = 1). It touches
/// only what reaches them: nodes whose abar and adot are both zero are skipped, a row is
/// written by its first reaching consumer (no clearing of the store), and the curvature
/// term of a node with zero second partials (+, -, a constant factor) or zero abar is not
/// formed. The sums are those of the dense sweep without its added zeros.
template <int P>
MAGMAS_SWEEP_TARGETS void reverse_sweep(const AdjointNode* nodes, int nn, int nz, int stride, const double* t,
                                        double* abar, char* live, double* adot) {
  const int S = P > 0 ? P : stride;
  for (int i = nn - 1; i >= nz; --i) {
    const double ab = abar[i];
    const double* ad = live[i] ? adot + static_cast<std::ptrdiff_t>(i) * S : nullptr;
    if (ab == 0.0 && ad == nullptr) continue;  // does not reach the weighted outputs
    const AdjointNode& e = nodes[i];
    const double* ta = t + static_cast<std::ptrdiff_t>(e.a) * S;
    double* aa = adot + static_cast<std::ptrdiff_t>(e.a) * S;
    abar[e.a] += e.da * ab;
    if (e.b >= 0) {
      const double* tb = t + static_cast<std::ptrdiff_t>(e.b) * S;
      double* ab_row = adot + static_cast<std::ptrdiff_t>(e.b) * S;
      abar[e.b] += e.db * ab;
      reverse_update<P>(aa, live[e.a], ad, e.da, ab, e.daa, ta, e.dab, tb, S);
      reverse_update<P>(ab_row, live[e.b], ad, e.db, ab, e.dab, ta, e.dbb, tb, S);
    } else {
      reverse_update<P>(aa, live[e.a], ad, e.da, ab, e.daa, ta, 0.0, ta, S);
    }
  }
}

/// Sweeps with tangents of compile-time capacity P (0: rows of nz entries, sized at run time).
template <int P>
class FixedCapacitySweeps final : public AdjointSweeps {
 public:
  explicit FixedCapacitySweeps(int nz) : nz_(nz) {}
  int capacity() const override { return P > 0 ? P : nz_; }

  void forward(const AdjointRecording& rec) override {
    const std::vector<AdjointNode>& nodes = rec.tape().nodes;
    const int nn = static_cast<int>(nodes.size());
    grow(t_, nn);
    forward_sweep<P>(nodes.data(), nn, nz_, capacity(), t_.data());
  }

  void jacobian(const int* outputs, int nf, double* J) const override {
    const int S = capacity();
    for (int o = 0; o < nf; ++o)
      for (int c = 0; c < nz_; ++c)
        J[static_cast<std::ptrdiff_t>(c) * nf + o] = outputs[o] >= 0 ? t_[static_cast<size_t>(outputs[o]) * S + c] : 0.0;
  }

  void hessian(const AdjointRecording& rec, const int* outputs, const double* w, int nf, double* H) override {
    const std::vector<AdjointNode>& nodes = rec.tape().nodes;
    const int nn = static_cast<int>(nodes.size()), S = capacity();
    abar_.assign(nn, 0.0);
    live_.assign(nn, 0);
    grow(adot_, nn);
    for (int o = 0; o < nf; ++o)
      if (outputs[o] >= 0) abar_[outputs[o]] += w[o];
    reverse_sweep<P>(nodes.data(), nn, nz_, S, t_.data(), abar_.data(), live_.data(), adot_.data());
    for (int i = 0; i < nz_; ++i)
      for (int c = 0; c < nz_; ++c)
        H[static_cast<std::ptrdiff_t>(i) * nz_ + c] = live_[i] ? adot_[static_cast<size_t>(i) * S + c] : 0.0;
  }

 private:
  void grow(std::vector<double>& v, int nn) const {
    const size_t need = static_cast<size_t>(nn) * capacity();
    if (v.size() < need) v.resize(need, 0.0);
  }
  int nz_;
  std::vector<double> t_, adot_;  // nodes x capacity, row-major
  std::vector<double> abar_;
  std::vector<char> live_;  // adot_ row i written in this sweep
};

}  // namespace

std::unique_ptr<AdjointSweeps> AdjointSweeps::make(int nz) {
  if (nz < 1) throw std::logic_error("AdjointSweeps::make: nz = " + std::to_string(nz) + ", expected >= 1");
  // Capacities: multiples of 4 up to 32, of 8 up to 64 (waste <= 1/3 for nz >= 12).
  switch ((nz <= 32 ? (nz + 3) / 4 * 4 : (nz + 7) / 8 * 8)) {
    case 4: return std::make_unique<FixedCapacitySweeps<4>>(nz);
    case 8: return std::make_unique<FixedCapacitySweeps<8>>(nz);
    case 12: return std::make_unique<FixedCapacitySweeps<12>>(nz);
    case 16: return std::make_unique<FixedCapacitySweeps<16>>(nz);
    case 20: return std::make_unique<FixedCapacitySweeps<20>>(nz);
    case 24: return std::make_unique<FixedCapacitySweeps<24>>(nz);
    case 28: return std::make_unique<FixedCapacitySweeps<28>>(nz);
    case 32: return std::make_unique<FixedCapacitySweeps<32>>(nz);
    case 40: return std::make_unique<FixedCapacitySweeps<40>>(nz);
    case 48: return std::make_unique<FixedCapacitySweeps<48>>(nz);
    case 56: return std::make_unique<FixedCapacitySweeps<56>>(nz);
    case 64: return std::make_unique<FixedCapacitySweeps<64>>(nz);
    default: return std::make_unique<FixedCapacitySweeps<0>>(nz);
  }
}

}  // namespace magmas::ocp

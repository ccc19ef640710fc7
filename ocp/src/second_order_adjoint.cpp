// Sweeps of the taped second-order adjoint (second_order_adjoint.hpp) for a
// run-time number of inputs, with fixed-capacity tangent vectors.
#include "magmas/ocp/second_order_adjoint.hpp"

#include <string>

namespace magmas::ocp {

namespace {

/// Sweeps with tangents of compile-time capacity P (Eigen::Dynamic: heap vectors of size nz).
template <int P>
class FixedCapacitySweeps final : public AdjointSweeps {
 public:
  using Vec = Eigen::Matrix<double, P, 1>;

  explicit FixedCapacitySweeps(int nz) : nz_(nz) {}
  int capacity() const override { return P == Eigen::Dynamic ? nz_ : P; }

  void forward(const AdjointRecording& rec) override {
    const std::vector<AdjointNode>& nodes = rec.tape().nodes;
    const int nn = static_cast<int>(nodes.size());
    grow(t_, nn);
    for (int i = 0; i < nz_; ++i) {
      t_[i].setZero();
      t_[i](i) = 1.0;
    }
    for (int i = nz_; i < nn; ++i) {
      const AdjointNode& e = nodes[i];
      if (e.b >= 0)
        t_[i] = e.da * t_[e.a] + e.db * t_[e.b];
      else
        t_[i] = e.da * t_[e.a];
    }
  }

  void jacobian(const int* outputs, int nf, double* J) const override {
    Eigen::Map<Eigen::MatrixXd> Jm(J, nf, nz_);
    for (int o = 0; o < nf; ++o) {
      if (outputs[o] >= 0)
        Jm.row(o) = t_[outputs[o]].head(nz_).transpose();
      else
        Jm.row(o).setZero();
    }
  }

  // The reverse sweep touches only what reaches the weighted outputs: a tangent adjoint
  // adot_[i] is written by the first consumer of node i that reaches (live_[i] = 0 before:
  // it is then zero and never read, so no clearing of the whole store), nodes whose
  // abar and adot are both zero are skipped, and the curvature term of a node with zero
  // second partials (+, -, a constant factor) or zero abar is not formed. The sums are
  // those of the dense sweep without its added zeros (issue 19: 1.6x less time here).
  void hessian(const AdjointRecording& rec, const int* outputs, const double* w, int nf, double* H) override {
    const std::vector<AdjointNode>& nodes = rec.tape().nodes;
    const int nn = static_cast<int>(nodes.size());
    abar_.assign(nn, 0.0);
    live_.assign(nn, 0);
    grow(adot_, nn);
    for (int o = 0; o < nf; ++o)
      if (outputs[o] >= 0) abar_[outputs[o]] += w[o];
    auto accumulate = [&](int k, const auto& value) {
      if (live_[k]) {
        adot_[k] += value;
      } else {
        adot_[k] = value;
        live_[k] = 1;
      }
    };
    for (int i = nn - 1; i >= nz_; --i) {
      const double ab = abar_[i];
      const bool has_dot = live_[i] != 0;
      if (ab == 0.0 && !has_dot) continue;  // does not reach the weighted outputs
      const Vec& ad = adot_[i];
      const AdjointNode& e = nodes[i];
      if (e.b >= 0) {
        abar_[e.a] += e.da * ab;
        abar_[e.b] += e.db * ab;
        const bool curved = ab != 0.0 && (e.daa != 0.0 || e.dab != 0.0 || e.dbb != 0.0);
        const Vec& ta = t_[e.a];
        const Vec& tb = t_[e.b];
        if (has_dot && curved) {
          accumulate(e.a, e.da * ad + ab * (e.daa * ta + e.dab * tb));
          accumulate(e.b, e.db * ad + ab * (e.dab * ta + e.dbb * tb));
        } else if (has_dot) {
          accumulate(e.a, e.da * ad);
          accumulate(e.b, e.db * ad);
        } else if (curved) {
          accumulate(e.a, ab * (e.daa * ta + e.dab * tb));
          accumulate(e.b, ab * (e.dab * ta + e.dbb * tb));
        }
      } else {
        abar_[e.a] += e.da * ab;
        const bool curved = ab != 0.0 && e.daa != 0.0;
        if (has_dot && curved)
          accumulate(e.a, e.da * ad + (ab * e.daa) * t_[e.a]);
        else if (has_dot)
          accumulate(e.a, e.da * ad);
        else if (curved)
          accumulate(e.a, (ab * e.daa) * t_[e.a]);
      }
    }
    Eigen::Map<Eigen::MatrixXd> Hm(H, nz_, nz_);
    for (int i = 0; i < nz_; ++i) {
      if (live_[i])
        Hm.col(i) = adot_[i].head(nz_);
      else
        Hm.col(i).setZero();
    }
  }

 private:
  using Store = std::vector<Vec, Eigen::aligned_allocator<Vec>>;
  void grow(Store& v, int nn) const {
    if (static_cast<int>(v.size()) >= nn) return;
    v.resize(nn, Vec::Zero(capacity()));
  }
  int nz_;
  Store t_, adot_;
  std::vector<double> abar_;
  std::vector<char> live_;  // adot_[i] written in this sweep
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
    default: return std::make_unique<FixedCapacitySweeps<Eigen::Dynamic>>(nz);
  }
}

}  // namespace magmas::ocp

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

  void hessian(const AdjointRecording& rec, const int* outputs, const double* w, int nf, double* H) override {
    const std::vector<AdjointNode>& nodes = rec.tape().nodes;
    const int nn = static_cast<int>(nodes.size());
    abar_.assign(nn, 0.0);
    grow(adot_, nn);
    for (int i = 0; i < nn; ++i) adot_[i].setZero();
    for (int o = 0; o < nf; ++o)
      if (outputs[o] >= 0) abar_[outputs[o]] += w[o];
    for (int i = nn - 1; i >= nz_; --i) {
      const double ab = abar_[i];
      const Vec& ad = adot_[i];
      const AdjointNode& e = nodes[i];
      if (ab == 0.0 && ad.isZero(0.0)) continue;  // does not reach the weighted outputs
      if (e.b >= 0) {
        abar_[e.a] += e.da * ab;
        abar_[e.b] += e.db * ab;
        adot_[e.a] += e.da * ad + ab * (e.daa * t_[e.a] + e.dab * t_[e.b]);
        adot_[e.b] += e.db * ad + ab * (e.dab * t_[e.a] + e.dbb * t_[e.b]);
      } else {
        abar_[e.a] += e.da * ab;
        adot_[e.a] += e.da * ad + (ab * e.daa) * t_[e.a];
      }
    }
    Eigen::Map<Eigen::MatrixXd> Hm(H, nz_, nz_);
    for (int i = 0; i < nz_; ++i) Hm.col(i) = adot_[i].head(nz_);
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

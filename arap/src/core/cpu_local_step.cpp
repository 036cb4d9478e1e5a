// The CPU local step: covariance, rotation fit and right-hand side, in parallel over vertices.
//
// Two passes over the one-rings, each reading flat per-entry arrays in order:
//   1. per vertex: S_i = Σ_j w_ij e_ij d_ijᵀ (e rest, d current edge), the rotation R_i
//      (warm-started from the vertex's last rotation, see closestRotationNear) and E_i;
//   2. per vertex: b_i = ½ (R_i Σ_j w_ij e_ij + Σ_j R_j w_ij e_ij), gathering the neighbours'
//      rotations of pass 1.
// The elements energy (one rotation per tetrahedron or triangle) runs pass 1 over the elements
// and pass 2 over the vertices, each gathering the rotations of the elements around it through
// the vertex-to-element CSR, so that no two threads write the same row. A planar model
// (dimension 2) fits every rotation about z (planarRotation), whichever the energy.
// Rest edges are recomputed from the rest positions rather than stored per entry: inside an
// iteration the solve streams the factor (70 MB at igea, 134k vertices) through the last-level
// cache, so what the local step reads comes from memory, and a stored edge per one-ring entry
// (19 MB there) cost more than gathering the rest positions (3 MB) twice.
#include <cmath>
#include <vector>

#include "arap/local_step.hpp"
#include "parallel.hpp"

namespace arap {

namespace {

// Vertices per chunk of the parallel loops; meshes of one chunk run on the calling thread.
constexpr std::int64_t kChunk = 2048;

template <class F>
void forChunks(std::int64_t n, F&& body) {
  detail::ThreadPool::shared().forChunks(
      n, kChunk, [&](std::int64_t begin, std::int64_t end, unsigned) { body(begin, end); });
}

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

inline Eigen::Map<const Vec3> row(const Positions& p, std::uint32_t i) {
  return Eigen::Map<const Vec3>(p.data() + 3 * static_cast<std::size_t>(i));
}
inline Eigen::Map<const RowMat3> rotationAt(const Rotations& r, std::uint32_t i) {
  return Eigen::Map<const RowMat3>(r.data() + 9 * static_cast<std::size_t>(i));
}

class CpuLocalStep final : public LocalStep {
 public:
  explicit CpuLocalStep(const ArapModel& model) : model_(model) {
    const Topology& t = model.topology;
    const std::size_t n = t.vertexCount();
    weightedEdgeSum_.assign(n, Vec3::Zero());
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e)
        weightedEdgeSum_[i] += model.edgeWeights[e] * (row(model.rest.positions, i) -
                                                       row(model.rest.positions, t.neighbors[e]));
    guesses_.assign(model.rotationCount(), Eigen::Quaterniond::Identity());
    planar_ = model.dimension == 2;
    // spokes_and_rims needs the per-face weights, which a volume's model does not have (such a
    // model is refused before it gets here; this keeps a stray one in bounds).
    rims_ = model.energyType == EnergyType::SpokesAndRims && !model.cornerWeights.empty();
    if (model.energyType == EnergyType::SrArap) {
      previous_.resize(static_cast<Eigen::Index>(n), 9);
      for (std::size_t i = 0; i < n; ++i)
        Eigen::Map<RowMat3>(previous_.data() + 9 * i).setIdentity();
    }
  }

  std::string name() const override { return "cpu"; }

  void fit(const Positions& current, const FitRequest& out) override {
    if (model_.elements.corners != 0) return fitElements(current, out);
    const auto n = static_cast<std::int64_t>(model_.rest.vertexCount());
    Rotations& rot = out.rotations ? *out.rotations : scratch_;
    rot.resize(n, 9);
    const bool rims = rims_;
    // (A volume's model has no smoothing coefficients: sr_arap is refused there.)
    const bool smooth =
        model_.energyType == EnergyType::SrArap && !model_.rotationSmoothing.empty();
    const bool wantEnergy = out.energy != nullptr;
    if (out.rhs) out.rhs->resize(n, 3);
    // One partial sum per chunk, added in order: the energy does not depend on scheduling.
    const auto chunks = static_cast<std::size_t>((n + kChunk - 1) / kChunk);
    chunkEnergy_.assign(chunks, 0.0);

    forChunks(n, [&](std::int64_t begin, std::int64_t end) {
      double energy = 0;
      for (std::int64_t i = begin; i < end; ++i) {
        const auto v = static_cast<std::uint32_t>(i);
        Mat3 s = rims ? rimsCovariance(v, current) : spokesCovariance(v, current);
        if (smooth) s += smoothingCovariance(v);
        const Mat3 r = fitRotation(s, guesses_[v]);
        Eigen::Map<RowMat3>(rot.data() + 9 * i) = r;
        if (wantEnergy) energy += rims ? rimsEnergy(v, current, r) : spokesEnergy(v, current, r);
      }
      chunkEnergy_[static_cast<std::size_t>(begin / kChunk)] = energy;
    });

    if (out.rhs || smooth) {
      forChunks(n, [&](std::int64_t begin, std::int64_t end) {
        double energy = 0;
        for (std::int64_t i = begin; i < end; ++i) {
          const auto v = static_cast<std::uint32_t>(i);
          if (out.rhs)
            Eigen::Map<Vec3>(out.rhs->data() + 3 * i) = rims ? rimsRhs(v, rot) : spokesRhs(v, rot);
          if (smooth && wantEnergy) energy += smoothingEnergy(v, rot);
        }
        chunkEnergy_[static_cast<std::size_t>(begin / kChunk)] += energy;
      });
    }
    if (smooth) previous_ = rot;
    if (out.energy) {
      double energy = 0;
      for (double e : chunkEnergy_) energy += e;
      *out.energy = energy;
    }
  }

 private:
  Mat3 fitRotation(const Mat3& s, Eigen::Quaterniond& guess) const {
    return planar_ ? planarRotation(s) : closestRotationNear(s, guess);
  }

  // Elements (libigl's ARAP_ENERGY_TYPE_ELEMENTS): pass 1 per element (covariance, rotation,
  // energy), pass 2 per vertex (the right-hand side).
  void fitElements(const Positions& current, const FitRequest& out) {
    const ElementData& el = model_.elements;
    const auto m = static_cast<std::int64_t>(el.count());
    const auto n = static_cast<std::int64_t>(model_.rest.vertexCount());
    Rotations& rot = out.rotations ? *out.rotations : scratch_;
    rot.resize(m, 9);
    const bool wantEnergy = out.energy != nullptr;
    chunkEnergy_.assign(static_cast<std::size_t>((m + kChunk - 1) / kChunk), 0.0);
    forChunks(m, [&](std::int64_t begin, std::int64_t end) {
      double energy = 0;
      for (std::int64_t t = begin; t < end; ++t) {
        const auto e = static_cast<std::uint32_t>(t);
        const Mat3 r = fitRotation(elementCovariance(e, current), guesses_[e]);
        Eigen::Map<RowMat3>(rot.data() + 9 * t) = r;
        if (wantEnergy) energy += elementEnergy(e, current, r);
      }
      chunkEnergy_[static_cast<std::size_t>(begin / kChunk)] = energy;
    });
    if (out.rhs) {
      out.rhs->resize(n, 3);
      forChunks(n, [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t i = begin; i < end; ++i)
          Eigen::Map<Vec3>(out.rhs->data() + 3 * i) =
              elementRhs(static_cast<std::uint32_t>(i), rot);
      });
    }
    if (out.energy) {
      double energy = 0;
      for (double e : chunkEnergy_) energy += e;
      *out.energy = energy;
    }
  }
  // Calls f(a, b, c) for every edge (a, b) of element t (local edge order) with its weight.
  template <class F>
  void forEachElementEdge(std::uint32_t t, F&& f) const {
    const ElementData& el = model_.elements;
    const int edges = el.edgesPerElement();
    const auto& local = el.corners == 4 ? kTetEdges : kTriangleEdges;
    const std::uint32_t* v = el.vertices.data() + static_cast<std::size_t>(t) * el.corners;
    const double* w = el.weights.data() + static_cast<std::size_t>(t) * edges;
    for (int k = 0; k < edges; ++k) f(v[local[k][0]], v[local[k][1]], w[k]);
  }
  // Σ w e_ab d_abᵀ and Σ w ‖d_ab − R e_ab‖² over the weighted edges a visitor (forEachElementEdge,
  // forEachRimEdge) visits: rest edges e, current edges d.
  template <class Visit>
  Mat3 covarianceOver(Visit&& visit, const Positions& cur) const {
    const Positions& p = model_.rest.positions;
    Mat3 s = Mat3::Zero();
    visit([&](std::uint32_t a, std::uint32_t b, double w) {
      s.noalias() += (w * (row(p, a) - row(p, b))) * (row(cur, a) - row(cur, b)).transpose();
    });
    return s;
  }
  template <class Visit>
  double energyOver(Visit&& visit, const Positions& cur, const Mat3& r) const {
    const Positions& p = model_.rest.positions;
    double e = 0;
    visit([&](std::uint32_t a, std::uint32_t b, double w) {
      e += w * ((row(cur, a) - row(cur, b)) - r * (row(p, a) - row(p, b))).squaredNorm();
    });
    return e;
  }
  // S_t = Σ_{ij∈t} c^t_ij e_ij d_ijᵀ.
  Mat3 elementCovariance(std::uint32_t t, const Positions& cur) const {
    return covarianceOver([&](auto&& f) { forEachElementEdge(t, f); }, cur);
  }
  double elementEnergy(std::uint32_t t, const Positions& cur, const Mat3& r) const {
    return energyOver([&](auto&& f) { forEachElementEdge(t, f); }, cur, r);
  }
  // b_i = Σ_{t∋i} Σ_{j∈t, j≠i} c^t_ij R_t (p_i − p_j).
  Vec3 elementRhs(std::uint32_t i, const Rotations& rot) const {
    const ElementData& el = model_.elements;
    const Positions& p = model_.rest.positions;
    Vec3 b = Vec3::Zero();
    for (std::uint32_t k = el.offsets[i]; k < el.offsets[i + 1]; ++k) {
      const std::uint32_t t = el.ids[k];
      Vec3 sum = Vec3::Zero();
      forEachElementEdge(t, [&](std::uint32_t a, std::uint32_t c, double w) {
        if (a == i) sum += w * (row(p, i) - row(p, c));
        if (c == i) sum += w * (row(p, i) - row(p, a));
      });
      b.noalias() += rotationAt(rot, t) * sum;
    }
    return b;
  }

  // Spokes (Sorkine & Alexa 2007, eq. 5 and 9), written on scalars over the flat arrays: this
  // is the inner loop of every iteration (Eigen's 3×3 expressions here took twice the
  // instructions).
  Mat3 spokesCovariance(std::uint32_t i, const Positions& cur) const {
    const Topology& t = model_.topology;
    const double* q = cur.data();
    const double* p = model_.rest.positions.data();
    const double* w = model_.edgeWeights.data();
    const double x = q[3 * i], y = q[3 * i + 1], z = q[3 * i + 2];
    const double px = p[3 * i], py = p[3 * i + 1], pz = p[3 * i + 2];
    double s00 = 0, s01 = 0, s02 = 0, s10 = 0, s11 = 0, s12 = 0, s20 = 0, s21 = 0, s22 = 0;
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      const std::size_t j = 3 * static_cast<std::size_t>(t.neighbors[k]);
      const double d0 = x - q[j], d1 = y - q[j + 1], d2 = z - q[j + 2];
      const double e0 = w[k] * (px - p[j]), e1 = w[k] * (py - p[j + 1]),
                   e2 = w[k] * (pz - p[j + 2]);
      s00 += e0 * d0, s01 += e0 * d1, s02 += e0 * d2;
      s10 += e1 * d0, s11 += e1 * d1, s12 += e1 * d2;
      s20 += e2 * d0, s21 += e2 * d1, s22 += e2 * d2;
    }
    Mat3 s;
    s << s00, s01, s02, s10, s11, s12, s20, s21, s22;
    return s;
  }
  // E_i = Σ_j w_ij ‖d_ij − R_i e_ij‖², written out (not expanded) so that a rigid pose gives
  // an energy at round-off level relative to zero, not relative to Σ w ‖e‖².
  double spokesEnergy(std::uint32_t i, const Positions& cur, const Mat3& r) const {
    const Topology& t = model_.topology;
    const double* q = cur.data();
    const double* p = model_.rest.positions.data();
    const double* w = model_.edgeWeights.data();
    const double x = q[3 * i], y = q[3 * i + 1], z = q[3 * i + 2];
    const double px = p[3 * i], py = p[3 * i + 1], pz = p[3 * i + 2];
    const double r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2), r10 = r(1, 0), r11 = r(1, 1),
                 r12 = r(1, 2), r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
    double energy = 0;
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      const std::size_t j = 3 * static_cast<std::size_t>(t.neighbors[k]);
      const double e0 = px - p[j], e1 = py - p[j + 1], e2 = pz - p[j + 2];
      const double f0 = (x - q[j]) - (r00 * e0 + r01 * e1 + r02 * e2);
      const double f1 = (y - q[j + 1]) - (r10 * e0 + r11 * e1 + r12 * e2);
      const double f2 = (z - q[j + 2]) - (r20 * e0 + r21 * e1 + r22 * e2);
      energy += w[k] * (f0 * f0 + f1 * f1 + f2 * f2);
    }
    return energy;
  }
  // b_i = Σ_j w_ij/2 (R_i + R_j) e_ij = ½ (R_i Σ_j w_ij e_ij + Σ_j R_j w_ij e_ij).
  Vec3 spokesRhs(std::uint32_t i, const Rotations& rot) const {
    const Topology& t = model_.topology;
    const double* p = model_.rest.positions.data();
    const double* w = model_.edgeWeights.data();
    const double* r = rot.data();
    const double px = p[3 * i], py = p[3 * i + 1], pz = p[3 * i + 2];
    const Vec3 own = rotationAt(rot, i) * weightedEdgeSum_[i];
    double b0 = own[0], b1 = own[1], b2 = own[2];
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      const std::size_t j = t.neighbors[k];
      const double* rj = r + 9 * j;
      const double e0 = w[k] * (px - p[3 * j]), e1 = w[k] * (py - p[3 * j + 1]),
                   e2 = w[k] * (pz - p[3 * j + 2]);
      b0 += rj[0] * e0 + rj[1] * e1 + rj[2] * e2;
      b1 += rj[3] * e0 + rj[4] * e1 + rj[5] * e2;
      b2 += rj[6] * e0 + rj[7] * e1 + rj[8] * e2;
    }
    return {0.5 * b0, 0.5 * b1, 0.5 * b2};
  }

  // sr_arap (Levi & Gotsman 2014, as CGAL's SRE_ARAP): c_i Σ_j R_jᵀ with the neighbours'
  // rotations of the previous fit. Maximising tr(R_i c_i Σ_j R_jᵀ) pulls R_i toward them.
  Mat3 smoothingCovariance(std::uint32_t i) const {
    const Topology& t = model_.topology;
    Mat3 sum = Mat3::Zero();
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e)
      sum += rotationAt(previous_, t.neighbors[e]).transpose();
    return model_.rotationSmoothing[i] * sum;
  }
  // c_i Σ_j ‖R_i − R_j‖²_F = c_i Σ_j (6 − 2 tr(R_iᵀ R_j)), with this fit's rotations.
  double smoothingEnergy(std::uint32_t i, const Rotations& rot) const {
    const Topology& t = model_.topology;
    const auto ri = rotationAt(rot, i);
    double sum = 0;
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e)
      sum += (ri - rotationAt(rot, t.neighbors[e])).squaredNorm();
    return model_.rotationSmoothing[i] * sum;
  }

  // Spokes and rims (Chao et al. 2010): every edge of every face around i, weighted by c^f.
  template <class F>
  void forEachRimEdge(std::uint32_t i, F&& f) const {
    const Topology& t = model_.topology;
    const Triangles& tri = model_.rest.triangles;
    for (std::uint32_t k = t.faceOffsets[i]; k < t.faceOffsets[i + 1]; ++k) {
      const std::uint32_t face = t.faceIds[k];
      for (int c = 0; c < 3; ++c)
        f(tri(face, (c + 1) % 3), tri(face, (c + 2) % 3), model_.cornerWeights[3 * face + c]);
    }
  }
  Mat3 rimsCovariance(std::uint32_t i, const Positions& cur) const {
    return covarianceOver([&](auto&& f) { forEachRimEdge(i, f); }, cur);
  }
  double rimsEnergy(std::uint32_t i, const Positions& cur, const Mat3& r) const {
    return energyOver([&](auto&& f) { forEachRimEdge(i, f); }, cur, r);
  }
  Vec3 rimsRhs(std::uint32_t i, const Rotations& rot) const {
    const Topology& t = model_.topology;
    const Triangles& tri = model_.rest.triangles;
    const Positions& p = model_.rest.positions;
    Vec3 b = Vec3::Zero();
    for (std::uint32_t k = t.faceOffsets[i]; k < t.faceOffsets[i + 1]; ++k) {
      const std::uint32_t face = t.faceIds[k];
      const Mat3 sum = rotationAt(rot, tri(face, 0)) + rotationAt(rot, tri(face, 1)) +
                       rotationAt(rot, tri(face, 2));
      for (int c = 0; c < 3; ++c) {
        // The two edges of this face that touch i: (i, j) is opposite the third corner.
        const std::uint32_t a = tri(face, (c + 1) % 3), bb = tri(face, (c + 2) % 3);
        if (a != i && bb != i) continue;
        const std::uint32_t j = a == i ? bb : a;
        b.noalias() += (model_.cornerWeights[3 * face + c] / 3.0) * (sum * (row(p, i) - row(p, j)));
      }
    }
    return b;
  }

  const ArapModel& model_;
  std::vector<Vec3> weightedEdgeSum_;        // #V: Σ_j w_ij e_ij
  std::vector<Eigen::Quaterniond> guesses_;  // rotationCount(): each rotation's last fit
  bool planar_ = false;                      // dimension 2: rotations about z
  bool rims_ = false;
  Rotations previous_;  // sr_arap: the last fit's rotations (#V by 9)
  Rotations scratch_;
  std::vector<double> chunkEnergy_;
};

}  // namespace

std::unique_ptr<LocalStep> makeCpuLocalStep(const ArapModel& model) {
  return std::make_unique<CpuLocalStep>(model);
}

double arapEnergy(const ArapModel& model, const Positions& current) {
  double energy = 0;
  CpuLocalStep step(model);
  step.fit(current, FitRequest{.energy = &energy});
  if (model.energyType != EnergyType::SrArap) return energy;
  // sr_arap's rotations depend on each other: refit with the positions held until they settle.
  for (int k = 0; k < 200; ++k) {
    const double last = energy;
    step.fit(current, FitRequest{.energy = &energy});
    if (std::abs(last - energy) <= 1e-15 * std::abs(energy)) break;
  }
  return energy;
}

}  // namespace arap

// The CPU local step: covariance, rotation fit and right-hand side, in parallel over vertices.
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

inline Vec3 row(const Positions& p, std::uint32_t i) {
  return p.row(i).transpose();
}
inline Mat3 rotationAt(const Rotations& r, std::uint32_t i) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r.row(i).data());
}

class CpuLocalStep final : public LocalStep {
 public:
  explicit CpuLocalStep(const ArapModel& model) : model_(model) {
    // Rest edges e_ij = p_i − p_j per one-ring entry, read in order instead of gathered.
    const Topology& t = model.topology;
    restEdges_.resize(t.neighbors.size());
    for (std::uint32_t i = 0; i < t.vertexCount(); ++i)
      for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e)
        restEdges_[e] = row(model.rest.positions, i) - row(model.rest.positions, t.neighbors[e]);
    bases_.assign(t.vertexCount(), Mat3::Identity());
  }

  std::string name() const override { return "cpu"; }

  void fit(const Positions& current, const FitRequest& out) override {
    const auto n = static_cast<std::int64_t>(model_.rest.vertexCount());
    Rotations& rot = out.rotations ? *out.rotations : scratch_;
    rot.resize(n, 9);
    const bool spokes = model_.energyType == EnergyType::Spokes;
    forChunks(n, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        const auto v = static_cast<std::uint32_t>(i);
        const Mat3 s = spokes ? spokesCovariance(v, current) : rimsCovariance(v, current);
        // The previous fit's singular vectors are a close guess: fewer Jacobi sweeps.
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rot.row(i).data()) =
            closestRotation(s, bases_[v]);
      }
    });
    if (out.rhs) out.rhs->resize(n, 3);
    // One partial sum per chunk, added in order: the energy does not depend on scheduling.
    chunkEnergy_.assign(static_cast<std::size_t>((n + kChunk - 1) / kChunk), 0.0);
    forChunks(n, [&](std::int64_t begin, std::int64_t end) {
      double energy = 0;
      for (std::int64_t i = begin; i < end; ++i) {
        const auto v = static_cast<std::uint32_t>(i);
        if (spokes) {
          energy += spokesRhsAndEnergy(v, current, rot, out.rhs);
        } else {
          if (out.rhs) out.rhs->row(i) = rimsRhs(v, rot).transpose();
          if (out.energy) energy += rimsEnergy(v, current, rotationAt(rot, v));
        }
      }
      chunkEnergy_[static_cast<std::size_t>(begin / kChunk)] = energy;
    });
    if (out.energy) {
      double energy = 0;
      for (double e : chunkEnergy_) energy += e;
      *out.energy = energy;
    }
  }

 private:
  // Spokes (Sorkine & Alexa 2007, eq. 5 and 9).
  Mat3 spokesCovariance(std::uint32_t i, const Positions& cur) const {
    const Topology& t = model_.topology;
    const Vec3 qi = row(cur, i);
    Mat3 s = Mat3::Zero();
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e)
      s.noalias() +=
          (model_.edgeWeights[e] * restEdges_[e]) * (qi - row(cur, t.neighbors[e])).transpose();
    return s;
  }
  // b_i = Σ_j w_ij/2 (R_i + R_j) e_ij, and E_i = Σ_j w_ij ‖e'_ij − R_i e_ij‖² in the same pass.
  double spokesRhsAndEnergy(std::uint32_t i, const Positions& cur, const Rotations& rot,
                            Positions* rhs) const {
    const Topology& t = model_.topology;
    const Mat3 ri = rotationAt(rot, i);
    const Vec3 qi = row(cur, i);
    Vec3 b = Vec3::Zero();
    double energy = 0;
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      const std::uint32_t j = t.neighbors[e];
      const double w = model_.edgeWeights[e];
      const Vec3 rie = ri * restEdges_[e];
      b.noalias() += (0.5 * w) * (rie + rotationAt(rot, j) * restEdges_[e]);
      energy += w * ((qi - row(cur, j)) - rie).squaredNorm();
    }
    if (rhs) rhs->row(i) = b.transpose();
    return energy;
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
    const Positions& p = model_.rest.positions;
    Mat3 s = Mat3::Zero();
    forEachRimEdge(i, [&](std::uint32_t a, std::uint32_t b, double w) {
      s.noalias() += w * (row(p, a) - row(p, b)) * (row(cur, a) - row(cur, b)).transpose();
    });
    return s;
  }
  double rimsEnergy(std::uint32_t i, const Positions& cur, const Mat3& r) const {
    const Positions& p = model_.rest.positions;
    double e = 0;
    forEachRimEdge(i, [&](std::uint32_t a, std::uint32_t b, double w) {
      e += w * ((row(cur, a) - row(cur, b)) - r * (row(p, a) - row(p, b))).squaredNorm();
    });
    return e;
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
  std::vector<Vec3> restEdges_;  // aligned with topology.neighbors
  std::vector<Mat3> bases_;      // #V: right singular vectors of the last fit
  Rotations scratch_;
  std::vector<double> chunkEnergy_;
};

}  // namespace

std::unique_ptr<LocalStep> makeCpuLocalStep(const ArapModel& model) {
  return std::make_unique<CpuLocalStep>(model);
}

double arapEnergy(const ArapModel& model, const Positions& current) {
  double energy = 0;
  CpuLocalStep(model).fit(current, FitRequest{.energy = &energy});
  return energy;
}

}  // namespace arap

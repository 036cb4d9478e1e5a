// The CPU local step: covariance, rotation fit and right-hand side, in parallel over vertices.
#include <omp.h>

#include "arap/local_step.hpp"

namespace arap {

namespace {

// Below this many vertices, waking threads costs more than the work.
constexpr std::int64_t kParallelMin = 4096;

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
  explicit CpuLocalStep(const ArapModel& model) : model_(model) {}

  std::string name() const override { return "cpu"; }

  void fit(const Positions& current, const FitRequest& out) override {
    const auto n = static_cast<std::int64_t>(model_.rest.vertexCount());
    Rotations& rot = out.rotations ? *out.rotations : scratch_;
    rot.resize(n, 9);
    double energy = 0;
    const bool spokes = model_.energyType == EnergyType::Spokes;
#pragma omp parallel for schedule(static) reduction(+ : energy) if (n >= kParallelMin)
    for (std::int64_t i = 0; i < n; ++i) {
      const auto v = static_cast<std::uint32_t>(i);
      const Mat3 s = spokes ? spokesCovariance(v, current) : rimsCovariance(v, current);
      const Mat3 r = closestRotation(s);
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rot.row(i).data()) = r;
      if (out.energy) energy += spokes ? spokesEnergy(v, current, r) : rimsEnergy(v, current, r);
    }
    if (out.energy) *out.energy = energy;
    if (!out.rhs) return;
    out.rhs->resize(n, 3);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::int64_t i = 0; i < n; ++i) {
      const auto v = static_cast<std::uint32_t>(i);
      out.rhs->row(i) = (spokes ? spokesRhs(v, rot) : rimsRhs(v, rot)).transpose();
    }
  }

 private:
  // Spokes (Sorkine & Alexa 2007, eq. 5 and 9).
  Mat3 spokesCovariance(std::uint32_t i, const Positions& cur) const {
    const Topology& t = model_.topology;
    const Vec3 pi = row(model_.rest.positions, i), qi = row(cur, i);
    Mat3 s = Mat3::Zero();
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      const std::uint32_t j = t.neighbors[e];
      s.noalias() += model_.edgeWeights[e] * (pi - row(model_.rest.positions, j)) *
                     (qi - row(cur, j)).transpose();
    }
    return s;
  }
  double spokesEnergy(std::uint32_t i, const Positions& cur, const Mat3& r) const {
    const Topology& t = model_.topology;
    const Vec3 pi = row(model_.rest.positions, i), qi = row(cur, i);
    double e = 0;
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      const std::uint32_t j = t.neighbors[k];
      e += model_.edgeWeights[k] *
           ((qi - row(cur, j)) - r * (pi - row(model_.rest.positions, j))).squaredNorm();
    }
    return e;
  }
  Vec3 spokesRhs(std::uint32_t i, const Rotations& rot) const {
    const Topology& t = model_.topology;
    const Vec3 pi = row(model_.rest.positions, i);
    const Mat3 ri = rotationAt(rot, i);
    Vec3 b = Vec3::Zero();
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      const std::uint32_t j = t.neighbors[e];
      b.noalias() += (0.5 * model_.edgeWeights[e]) *
                     ((ri + rotationAt(rot, j)) * (pi - row(model_.rest.positions, j)));
    }
    return b;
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
  Rotations scratch_;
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

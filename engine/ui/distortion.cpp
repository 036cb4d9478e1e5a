#include "engine/ui/distortion.hpp"

#include <algorithm>
#include <cmath>

namespace engine::ui {

namespace {

Eigen::Vector3d row(const arap::Positions& p, std::uint32_t v) {
  return p.row(Eigen::Index(v)).transpose();
}

using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// The elements energy has one rotation per element: each element's energy is shared equally by
// its corners.
std::vector<double> elementVertexEnergies(const arap::ArapModel& model,
                                          const arap::Rotations& rotations,
                                          const arap::Positions& pose) {
  const arap::ElementData& el = model.elements;
  const arap::Positions& p = model.rest.positions;
  const int edges = el.edgesPerElement();
  const auto& local = el.corners == 4 ? arap::kTetEdges : arap::kTriangleEdges;
  std::vector<double> out(model.rest.vertexCount(), 0.0);
  for (std::size_t t = 0; t < el.count() && Eigen::Index(t) < rotations.rows(); ++t) {
    const Eigen::Map<const RowMat3> r(rotations.data() + 9 * t);
    const std::uint32_t* v = el.vertices.data() + t * el.corners;
    double e = 0;
    for (int k = 0; k < edges; ++k) {
      const std::uint32_t a = v[local[k][0]], b = v[local[k][1]];
      e += el.weights[t * edges + k] *
           ((row(pose, a) - row(pose, b)) - r * (row(p, a) - row(p, b))).squaredNorm();
    }
    for (int c = 0; c < el.corners; ++c) out[v[c]] += e / el.corners;
  }
  return out;
}

}  // namespace

std::vector<double> vertexEnergies(const arap::ArapModel& model, arap::LocalStep& step,
                                   const arap::Positions& pose) {
  const std::size_t n = model.rest.vertexCount();
  arap::Positions rhs(Eigen::Index(n), 3);
  arap::Rotations rotations(Eigen::Index(model.rotationCount()), 9);
  step.fit(pose, {&rhs, &rotations, nullptr});
  if (model.elements.corners != 0) return elementVertexEnergies(model, rotations, pose);
  if (std::size_t(rotations.rows()) < n) return std::vector<double>(n, 0.0);
  const arap::Topology& t = model.topology;
  const arap::Positions& p = model.rest.positions;
  std::vector<double> out(n, 0.0);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(rotations.data() +
                                                                           9 * std::size_t(i));
    double e = 0;
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      const std::uint32_t j = t.neighbors[k];
      e += model.edgeWeights[k] *
           ((row(pose, i) - row(pose, j)) - r * (row(p, i) - row(p, j))).squaredNorm();
    }
    out[i] = e;
  }
  return out;
}

double restEdgeEnergy(const arap::ArapModel& model) {
  const arap::Topology& t = model.topology;
  const arap::Positions& p = model.rest.positions;
  double sum = 0;
  for (std::uint32_t i = 0; i + 1 < t.offsets.size(); ++i)
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k)
      sum += model.edgeWeights[k] * (row(p, i) - row(p, t.neighbors[k])).squaredNorm();
  return sum;
}

void distortionColour(double s, float rgb[3]) {
  s = std::clamp(std::isfinite(s) ? s : 0.0, 0.0, 1.0);
  // Piecewise linear through blue, cyan-green, yellow and red.
  constexpr float kStops[4][3] = {
      {0.15f, 0.25f, 0.85f}, {0.10f, 0.75f, 0.45f}, {0.95f, 0.85f, 0.15f}, {0.90f, 0.15f, 0.10f}};
  const double x = s * 3.0;
  const int k = std::min(2, int(x));
  const float f = float(x - k);
  for (int c = 0; c < 3; ++c) rgb[c] = kStops[k][c] + f * (kStops[k + 1][c] - kStops[k][c]);
}

}  // namespace engine::ui

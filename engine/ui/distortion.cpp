#include "engine/ui/distortion.hpp"

#include <algorithm>
#include <cmath>

namespace engine::ui {

namespace {

Eigen::Vector3d row(const arap::Positions& p, std::uint32_t v) {
  return p.row(Eigen::Index(v)).transpose();
}

}  // namespace

std::vector<double> vertexEnergies(const arap::ArapModel& model, arap::LocalStep& step,
                                   const arap::Positions& pose) {
  const std::size_t n = model.rest.vertexCount();
  arap::Positions rhs(Eigen::Index(n), 3);
  arap::Rotations rotations(Eigen::Index(n), 9);
  step.fit(pose, {&rhs, &rotations, nullptr});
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

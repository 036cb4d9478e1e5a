#pragma once
// What the GPU-against-CPU tests of the local step measure a fit by: the covariance a rotation
// is fitted to, how much the closest rotation amplifies an error in it, and the size of a float
// rounding of the energy. One definition for every energy (vertex one-rings, spokes and rims,
// sr_arap's smoothing term, elements).
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "arap/model.hpp"

namespace test {

/// S_r = Σ w (p_a − p_b)(q_a − q_b)ᵀ of rotation r (element r, or vertex r's spokes or its faces'
/// edges for spokes_and_rims), as the CPU step forms it.
inline Eigen::Matrix3d fitCovariance(const arap::ArapModel& model, const arap::Positions& q,
                                     std::size_t r) {
  const arap::Positions& p = model.rest.positions;
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  auto add = [&](std::uint32_t a, std::uint32_t b, double w) {
    s += w * (p.row(a) - p.row(b)).transpose() * (q.row(a) - q.row(b));
  };
  const arap::ElementData& el = model.elements;
  if (el.corners != 0) {
    const int edges = el.edgesPerElement();
    for (int k = 0; k < edges; ++k) {
      const int* ab = el.corners == 4 ? arap::kTetEdges[k] : arap::kTriangleEdges[k];
      add(el.vertices[r * el.corners + ab[0]], el.vertices[r * el.corners + ab[1]],
          el.weights[r * edges + k]);
    }
    return s;
  }
  const auto& t = model.topology;
  const auto i = static_cast<std::uint32_t>(r);
  if (model.energyType != arap::EnergyType::SpokesAndRims) {
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k)
      add(i, t.neighbors[k], model.edgeWeights[k]);
    return s;
  }
  for (std::uint32_t k = t.faceOffsets[i]; k < t.faceOffsets[i + 1]; ++k) {
    const std::uint32_t f = t.faceIds[k];
    for (int c = 0; c < 3; ++c)
      add(model.rest.triangles(f, (c + 1) % 3), model.rest.triangles(f, (c + 2) % 3),
          model.cornerWeights[3 * f + c]);
  }
  return s;
}

/// How much the closest rotation to S amplifies a relative perturbation of S: σ1 / (σ2 + σ3), or
/// σ1 / (σ2 − σ3) in the reflection case (det S < 0).
inline double fitConditioning(const Eigen::Matrix3d& s) {
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(s).singularValues();
  const double gap = s.determinant() < 0 ? sv[1] - sv[2] : sv[1] + sv[2];
  return gap > 0 ? sv[0] / gap : std::numeric_limits<double>::infinity();
}

/// Σ |w| ‖p_a − p_b‖² over the energy's terms at `p` (each spoke or rim edge as often as the
/// energy counts it; sr_arap's c_i ‖R_i − R_j‖²_F at its bound 8 c_i): the size of a float
/// rounding of the energy.
inline double energyScale(const arap::ArapModel& model, const arap::Positions& p) {
  double s = 0;
  const arap::ElementData& el = model.elements;
  if (el.corners != 0) {
    const int edges = el.edgesPerElement();
    for (std::size_t t = 0; t < el.count(); ++t)
      for (int k = 0; k < edges; ++k) {
        const int* ab = el.corners == 4 ? arap::kTetEdges[k] : arap::kTriangleEdges[k];
        const auto a = el.vertices[t * el.corners + ab[0]], b = el.vertices[t * el.corners + ab[1]];
        s += std::abs(el.weights[t * edges + k]) * (p.row(a) - p.row(b)).squaredNorm();
      }
    return s;
  }
  const auto& t = model.topology;
  if (model.energyType == arap::EnergyType::SpokesAndRims) {
    for (std::size_t f = 0; f < model.rest.faceCount(); ++f)
      for (int c = 0; c < 3; ++c) {
        const auto a = model.rest.triangles(f, (c + 1) % 3),
                   b = model.rest.triangles(f, (c + 2) % 3);
        s += 3 * std::abs(model.cornerWeights[3 * f + c]) * (p.row(a) - p.row(b)).squaredNorm();
      }
    return s;
  }
  for (std::uint32_t i = 0; i < t.vertexCount(); ++i)
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      s += std::abs(model.edgeWeights[k]) * (p.row(i) - p.row(t.neighbors[k])).squaredNorm();
      if (model.energyType == arap::EnergyType::SrArap) s += 8 * model.rotationSmoothing[i];
    }
  return s;
}

}  // namespace test

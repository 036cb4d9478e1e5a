// The CPU local step against the formulas of the scenario README, written out naively here.
#include "arap/local_step.hpp"

#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "arap/generate.hpp"
#include "arap/scenario.hpp"

namespace {

using Mat3 = Eigen::Matrix3d;

Mat3 randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized().toRotationMatrix();
}

// Reference: Eigen's JacobiSVD, R = V Uᵀ with U's last column flipped when det < 0.
Mat3 referenceRotation(const Mat3& s) {
  Eigen::JacobiSVD<Mat3> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 u = svd.matrixU();
  if ((svd.matrixV() * u.transpose()).determinant() < 0) u.col(2) = -u.col(2);
  return svd.matrixV() * u.transpose();
}

TEST(ClosestRotation, RecoversTheRotationOfAnSpdTimesRotation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (int k = 0; k < 200; ++k) {
    const Mat3 r = randomRotation(rng);
    Mat3 a;
    for (int i = 0; i < 9; ++i) a.data()[i] = g(rng);
    const Mat3 c = a * a.transpose() + 0.1 * Mat3::Identity();  // SPD
    // S = C Rᵀ (rest covariance times the rotation): the fit must return R.
    EXPECT_LT((arap::closestRotation(c * r.transpose()) - r).norm(), 1e-10);
  }
}

TEST(ClosestRotation, MatchesSvdIncludingReflectionsAndRankDeficiency) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int k = 0; k < 500; ++k) {
    Mat3 s;
    for (int i = 0; i < 9; ++i) s.data()[i] = g(rng);
    if (k % 3 == 1) {  // rank 2: a flat one-ring
      Eigen::JacobiSVD<Mat3> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Vector3d sigma = svd.singularValues();
      sigma[2] = 0;
      s = svd.matrixU() * sigma.asDiagonal() * svd.matrixV().transpose();
    }
    const Mat3 r = arap::closestRotation(s);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    EXPECT_LT((r * r.transpose() - Mat3::Identity()).norm(), 1e-12);
    EXPECT_LT((r - referenceRotation(s)).norm(), 1e-8) << "case " << k;
    // Warm-started from another basis, the answer is the same.
    Mat3 basis = randomRotation(rng);
    EXPECT_LT((arap::closestRotation(s, basis) - r).norm(), 1e-8);
  }
}

TEST(ClosestRotation, ZeroCovarianceGivesIdentity) {
  EXPECT_EQ(arap::closestRotation(Mat3::Zero()), Mat3::Identity());
}

// E with fixed rotations, straight from the scenario README's definitions.
double energyWithRotations(const arap::ArapModel& m, const arap::Positions& q,
                           const arap::Rotations& rot) {
  const auto& p = m.rest.positions;
  auto R = [&](std::uint32_t i) {
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rot.row(i).data());
  };
  double e = 0;
  if (m.energyType == arap::EnergyType::Spokes) {
    const auto& t = m.topology;
    for (std::uint32_t i = 0; i < t.vertexCount(); ++i)
      for (auto k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
        const auto j = t.neighbors[k];
        const Eigen::Vector3d d =
            (q.row(i) - q.row(j)).transpose() - R(i) * (p.row(i) - p.row(j)).transpose();
        e += m.edgeWeights[k] * d.squaredNorm();
      }
    return e;
  }
  const auto& tri = m.rest.triangles;
  for (Eigen::Index f = 0; f < tri.rows(); ++f)
    for (int corner = 0; corner < 3; ++corner) {
      const auto i = tri(f, corner);
      for (int c = 0; c < 3; ++c) {
        const auto a = tri(f, (c + 1) % 3), b = tri(f, (c + 2) % 3);
        const Eigen::Vector3d d =
            (q.row(a) - q.row(b)).transpose() - R(i) * (p.row(a) - p.row(b)).transpose();
        e += m.cornerWeights[3 * f + c] * d.squaredNorm();
      }
    }
  return e;
}

class LocalStepFormulas
    : public ::testing::TestWithParam<std::tuple<arap::WeightType, arap::EnergyType>> {};

// With rotations held fixed, E is quadratic in the positions and its gradient is
// 2κ (L q − b), κ = 2 for spokes and 3 for spokes and rims: the global step's system solves
// ∇E = 0. A finite-difference check of that ties b and L to the energy's definition.
TEST_P(LocalStepFormulas, RhsIsTheEnergyGradientAndEnergyMatches) {
  const auto [weights, energy] = GetParam();
  const auto tube = arap::makeTube(6, 5);
  const auto model = arap::buildModel(tube, weights, energy);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 0.05);
  arap::Positions q = tube.positions;
  for (Eigen::Index i = 0; i < q.size(); ++i) q.data()[i] += g(rng);

  auto step = arap::makeCpuLocalStep(model);
  arap::Positions b;
  arap::Rotations rot;
  double e = 0;
  step->fit(q, arap::FitRequest{.rhs = &b, .rotations = &rot, .energy = &e});
  EXPECT_NEAR(e, energyWithRotations(model, q, rot), 1e-12 * e);
  EXPECT_NEAR(e, arap::arapEnergy(model, q), 1e-12 * e);

  const double kappa = energy == arap::EnergyType::Spokes ? 2 : 3;
  const auto& t = model.topology;
  for (std::uint32_t i = 0; i < t.vertexCount(); i += 7)
    for (int c = 0; c < 3; ++c) {
      double lq = 0;
      for (auto k = t.offsets[i]; k < t.offsets[i + 1]; ++k)
        lq += model.edgeWeights[k] * (q(i, c) - q(t.neighbors[k], c));
      const double h = 1e-6;
      arap::Positions plus = q, minus = q;
      plus(i, c) += h;
      minus(i, c) -= h;
      const double gradient =
          (energyWithRotations(model, plus, rot) - energyWithRotations(model, minus, rot)) /
          (2 * h);
      EXPECT_NEAR(gradient, 2 * kappa * (lq - b(i, c)), 1e-6)
          << "vertex " << i << " coordinate " << c;
    }
}

INSTANTIATE_TEST_SUITE_P(All, LocalStepFormulas,
                         ::testing::Combine(::testing::Values(arap::WeightType::Cotan,
                                                              arap::WeightType::CotanClamped,
                                                              arap::WeightType::Uniform),
                                            ::testing::Values(arap::EnergyType::Spokes,
                                                              arap::EnergyType::SpokesAndRims)));

TEST(Weights, CotanOfARightIsoscelesPair) {
  // Two right triangles sharing the hypotenuse 0–2: the angles opposite it are 90°, cot = 0;
  // the edge 0–1 is a boundary edge opposite a 45° angle: w = ½ cot 45° = ½.
  arap::Mesh m;
  m.positions.resize(4, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.triangles.resize(2, 3);
  m.triangles << 0, 1, 2, 0, 2, 3;
  const auto model = arap::buildModel(m, arap::WeightType::Cotan, arap::EnergyType::Spokes);
  EXPECT_NEAR(model.edgeWeights[model.topology.find(0, 2)], 0.0, 1e-15);
  EXPECT_NEAR(model.edgeWeights[model.topology.find(0, 1)], 0.5, 1e-15);
  EXPECT_NEAR(model.edgeWeights[model.topology.find(1, 0)], 0.5, 1e-15);
}

TEST(Weights, ClampedDropsNegativeCotangents) {
  arap::Mesh m;  // a very obtuse triangle pair: the shared edge has a negative weight
  m.positions.resize(4, 3);
  m.positions << 0, 0, 0, 2, 0, 0, 1, 0.1, 0, 1, -0.1, 0;
  m.triangles.resize(2, 3);
  m.triangles << 0, 1, 2, 1, 0, 3;
  const auto cot = arap::buildModel(m, arap::WeightType::Cotan, arap::EnergyType::Spokes);
  const auto clamped =
      arap::buildModel(m, arap::WeightType::CotanClamped, arap::EnergyType::Spokes);
  const auto e = cot.topology.find(0, 1);
  EXPECT_LT(cot.edgeWeights[e], 0);
  EXPECT_EQ(clamped.edgeWeights[e], 0);
}

}  // namespace

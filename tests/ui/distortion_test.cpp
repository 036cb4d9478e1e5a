// Per-vertex energies of the distortion map.
#include <numeric>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/scenario.hpp"
#include "engine/ui/distortion.hpp"

namespace engine::ui {
namespace {

TEST(Distortion, ZeroForARigidMotionAndSumsToTheSpokesEnergy) {
  arap::Mesh tube = arap::makeTube(24, 10);
  const arap::ArapModel model =
      arap::buildModel(tube, arap::WeightType::CotanClamped, arap::EnergyType::Spokes);
  auto step = arap::makeCpuLocalStep(model);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  arap::Positions moved = tube.positions;
  for (Eigen::Index v = 0; v < moved.rows(); ++v)
    moved.row(v) =
        (r * tube.positions.row(v).transpose()).transpose() + Eigen::RowVector3d(1, 2, 3);
  const auto rigid = vertexEnergies(model, *step, moved);
  ASSERT_EQ(rigid.size(), tube.vertexCount());
  for (double e : rigid) EXPECT_NEAR(e, 0.0, 1e-12);

  // Stretch the right half: energy there, none far to the left, and the sum is the energy.
  arap::Positions bent = tube.positions;
  for (Eigen::Index v = 0; v < bent.rows(); ++v)
    if (bent(v, 0) > 0) bent(v, 0) *= 1.3;
  const auto e = vertexEnergies(model, *step, bent);
  const double sum = std::accumulate(e.begin(), e.end(), 0.0);
  EXPECT_NEAR(sum, arap::arapEnergy(model, bent), 1e-9 * sum);
  double left = 0, right = 0;
  for (Eigen::Index v = 0; v < bent.rows(); ++v)
    (tube.positions(v, 0) < -0.5 ? left : right) += e[std::size_t(v)];
  EXPECT_NEAR(left, 0.0, 1e-12 * right);
  EXPECT_GT(right, 0.0);
  EXPECT_GT(restEdgeEnergy(model), sum);
}

TEST(Distortion, ColourRampEnds) {
  float rgb[3];
  distortionColour(0.0, rgb);
  EXPECT_GT(rgb[2], rgb[0]);  // blue
  distortionColour(1.0, rgb);
  EXPECT_GT(rgb[0], rgb[2]);   // red
  distortionColour(7.0, rgb);  // clamped
  EXPECT_GT(rgb[0], rgb[2]);
}

}  // namespace
}  // namespace engine::ui

// Planar ARAP (dimension 2): rotations about z fitted to the covariance's xy block, against a
// dense reference with 2×2 SVD fits (dense_reference.hpp), after 1, 10 and 100 plain
// iterations; the pose keeps its plane exactly.
#include <random>

#include <gtest/gtest.h>

#include "arap/deformer.hpp"
#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/scenario.hpp"
#include "dense_reference.hpp"

namespace {

using arap::EnergyType;
using arap::WeightType;

constexpr double kPlane = 0.75;

// An nx × ny grid of jittered points at z = kPlane, two triangles per cell (some obtuse, so some
// cotangent weights are negative).
arap::Mesh planarGrid(int nx, int ny, double jitter, unsigned seed = 3) {
  arap::Mesh m;
  const auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (nx + 1) + i); };
  m.positions.resize((nx + 1) * (ny + 1), 3);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.positions.row(id(i, j)) << i + u(rng), j + u(rng), kPlane;
  m.triangles.resize(2 * nx * ny, 3);
  Eigen::Index f = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.triangles.row(f++) << id(i, j), id(i + 1, j), id(i + 1, j + 1);
      m.triangles.row(f++) << id(i, j), id(i + 1, j + 1), id(i, j + 1);
    }
  return m;
}

// Fixed: the left column; handle: the right column, moved in the plane and turned about z.
arap::Scenario bendGrid(const arap::Mesh& m, EnergyType energy) {
  const double lo = m.positions.col(0).minCoeff(), hi = m.positions.col(0).maxCoeff();
  arap::Scenario s;
  s.mesh = "grid";
  s.energy = energy;
  arap::HandleGroup h;
  for (Eigen::Index v = 0; v < m.positions.rows(); ++v) {
    if (m.positions(v, 0) < lo + 0.5) s.constraints.fixed.push_back(v);
    if (m.positions(v, 0) > hi - 0.5) h.vertices.push_back(v);
  }
  h.transform.translate = {0.5, 1.5, 0};
  h.transform.axis = {0, 0, -1};
  h.transform.degrees = 60;
  h.transform.pivot = m.positions.colwise().mean().transpose();
  s.constraints.handles.push_back(h);
  return s;
}

test::DenseArap denseModel(const arap::Mesh& m, WeightType weights, EnergyType energy) {
  test::DenseArap d;
  d.rest = m.positions;
  d.dimension = 2;
  const std::vector<double> half = test::halfCotAngles(m.positions, m.triangles);
  const auto weight = [&](double c) {
    if (weights == WeightType::Uniform) return energy == EnergyType::Elements ? 0.5 : 1.0;
    return weights == WeightType::CotanClamped ? std::max(0.0, c) : c;
  };
  if (energy == EnergyType::Elements) {
    for (Eigen::Index f = 0; f < m.triangles.rows(); ++f) {
      std::vector<test::WeightedEdge> g;
      for (int k = 0; k < 3; ++k)
        g.push_back(
            {m.triangles(f, (k + 1) % 3), m.triangles(f, (k + 2) % 3), weight(half[3 * f + k])});
      d.groups.push_back(std::move(g));
    }
    return d;
  }
  std::vector<test::WeightedEdge> contributions;
  for (Eigen::Index f = 0; f < m.triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      contributions.push_back(
          {m.triangles(f, (k + 1) % 3), m.triangles(f, (k + 2) % 3), half[3 * f + k]});
  test::addSpokeGroups(d, m.positions.rows(), contributions, weight);
  return d;
}

struct Case {
  WeightType weights;
  EnergyType energy;
};

class PlanarReference : public ::testing::TestWithParam<Case> {};

TEST_P(PlanarReference, PlainIterationsMatchTheDenseReference) {
  const auto [weights, energy] = GetParam();
  const arap::Mesh m = planarGrid(8, 5, 0.3);
  const arap::Scenario s = bendGrid(m, energy);
  auto dimension = arap::resolveDimension(s, m);
  ASSERT_TRUE(dimension.ok()) << dimension.error().message;
  ASSERT_EQ(*dimension, 2);  // the default for a planar surface
  const auto model = arap::buildModel(m, weights, energy, arap::kDefaultSrAlpha, 2);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local, {.acceleration = arap::Acceleration::None});
  ASSERT_TRUE(d.setConstraints(s.constraints).ok());

  const test::DenseArap ref = denseModel(m, weights, energy);
  const auto mask = s.constraints.constrainedMask(m.vertexCount());
  Eigen::MatrixXd x = test::start(m, s.constraints);
  const double diagonal = arap::boundingBoxDiagonal(m.positions);
  int done = 0;
  for (int k : {1, 10, 100}) {
    for (; done < k; ++done) {
      x = test::iterate(ref, mask, x);
      d.iterate();
    }
    EXPECT_LT(test::maxDistance(d.positions(), x), 1e-9 * diagonal) << k << " iterations";
    for (Eigen::Index v = 0; v < m.positions.rows(); ++v)
      ASSERT_EQ(d.positions()(v, 2), kPlane) << "vertex " << v << " after " << k;
  }
  EXPECT_GT(test::maxDistance(x, test::start(m, s.constraints)), 0.1);
}

INSTANTIATE_TEST_SUITE_P(PlanarWeightsAndEnergies, PlanarReference,
                         ::testing::Values(Case{WeightType::Cotan, EnergyType::Elements},
                                           Case{WeightType::Uniform, EnergyType::Elements},
                                           Case{WeightType::Cotan, EnergyType::Spokes},
                                           Case{WeightType::CotanClamped, EnergyType::Spokes}));

TEST(Planar, ConvergedStaysInThePlaneIsAFixedPointAndNoWorseThanPlain) {
  const arap::Mesh m = planarGrid(8, 5, 0.3);
  const arap::Scenario s = bendGrid(m, EnergyType::Elements);
  const auto model =
      arap::buildModel(m, WeightType::Cotan, EnergyType::Elements, arap::kDefaultSrAlpha, 2);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer accelerated(model, *local);  // Anderson: extrapolations must keep z too
  ASSERT_TRUE(accelerated.setConstraints(s.constraints).ok());
  accelerated.run(5000, 1e-12);
  ASSERT_TRUE(accelerated.converged());
  for (Eigen::Index v = 0; v < m.positions.rows(); ++v)
    ASSERT_EQ(accelerated.positions()(v, 2), kPlane) << "vertex " << v;

  const test::DenseArap ref = denseModel(m, WeightType::Cotan, EnergyType::Elements);
  const Eigen::MatrixXd x = accelerated.positions();
  const Eigen::MatrixXd next =
      test::iterate(ref, s.constraints.constrainedMask(m.vertexCount()), x);
  EXPECT_LT(test::maxDistance(next, x), 1e-8 * arap::boundingBoxDiagonal(m.positions));

  auto plainStep = arap::makeCpuLocalStep(model);
  arap::Deformer plain(model, *plainStep, {.acceleration = arap::Acceleration::None});
  ASSERT_TRUE(plain.setConstraints(s.constraints).ok());
  for (int k = 0; k < 1000; ++k) plain.iterate();
  const double e1000 = plain.energy();
  EXPECT_LE(accelerated.energy(), e1000 + 1e-6 * std::abs(e1000));
}

TEST(Planar, RotationIsTheClosestAboutZ) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int k = 0; k < 100; ++k) {
    Eigen::Matrix3d s;
    for (int i = 0; i < 9; ++i) s.data()[i] = g(rng);
    const Eigen::Matrix3d r = arap::planarRotation(s);
    EXPECT_LT((r - test::fitRotation(s, 2)).norm(), 1e-12);
    EXPECT_EQ(r(2, 2), 1.0);
    EXPECT_EQ(r(0, 2), 0.0);
    EXPECT_EQ(r(2, 1), 0.0);
  }
  EXPECT_EQ(arap::planarRotation(Eigen::Matrix3d::Zero()), Eigen::Matrix3d::Identity());
}

// A 3D model of the same flat mesh may turn out of the plane; the planar one may not.
TEST(Planar, SpokesAndRimsKeepThePlane) {
  const arap::Mesh m = planarGrid(6, 4, 0.2);
  const arap::Scenario s = bendGrid(m, EnergyType::SpokesAndRims);
  const auto model = arap::buildModel(m, WeightType::CotanClamped, EnergyType::SpokesAndRims,
                                      arap::kDefaultSrAlpha, 2);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local);
  ASSERT_TRUE(d.setConstraints(s.constraints).ok());
  d.run(200);
  for (Eigen::Index v = 0; v < m.positions.rows(); ++v)
    ASSERT_EQ(d.positions()(v, 2), kPlane) << "vertex " << v;
  EXPECT_GT(test::maxDistance(d.positions(), m.positions), 0.5);
}

TEST(PlanarScenario, DimensionDefaultsAndRefusals) {
  const arap::Mesh flat = planarGrid(3, 2, 0.1);
  arap::Mesh bumpy = flat;
  bumpy.positions(4, 2) += 1e-3;
  arap::Scenario s = bendGrid(flat, EnergyType::Spokes);
  ASSERT_EQ(arap::resolveDimension(s, flat).value(), 2);
  EXPECT_EQ(arap::resolveDimension(s, bumpy).value(), 3);
  s.dimension = 3;
  EXPECT_EQ(arap::resolveDimension(s, flat).value(), 3);

  s.dimension = 2;
  auto bad = arap::resolveDimension(s, bumpy);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("not planar"), std::string::npos) << bad.error().message;

  // A flat sheet whose handle leaves its plane (lifted, or turned about another axis than z)
  // is a 3D problem by default, as the shared square_21 bend is; asked for 2D, it is refused.
  arap::Scenario lifted = bendGrid(flat, EnergyType::Spokes);
  lifted.constraints.handles[0].transform.translate.z() = 0.1;
  EXPECT_EQ(arap::resolveDimension(lifted, flat).value(), 3);
  lifted.dimension = 2;
  bad = arap::resolveDimension(lifted, flat);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("handles[0].translate"), std::string::npos);
  arap::Scenario tilted = bendGrid(flat, EnergyType::Spokes);
  tilted.constraints.handles[0].transform.axis = {0, 1, 1};
  EXPECT_EQ(arap::resolveDimension(tilted, flat).value(), 3);
  tilted.dimension = 2;
  bad = arap::resolveDimension(tilted, flat);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("handles[0].rotate"), std::string::npos);
}

TEST(PlanarScenario, ParsedWrittenAndRefused) {
  auto s = arap::parseScenario(R"({"mesh": "m.obj", "energy": "elements", "dimension": 2})", "x");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->dimension, 2);
  EXPECT_EQ(s->energy, EnergyType::Elements);
  auto again = arap::parseScenario(arap::toJson(*s), "y");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->dimension, 2);
  EXPECT_EQ(again->energy, EnergyType::Elements);
  EXPECT_EQ(arap::parseScenario(R"({"mesh": "m.obj"})", "x")->dimension, 0);
  for (const char* text :
       {R"({"mesh": "m.obj", "dimension": 4})", R"({"mesh": "m.obj", "dimension": 2.5})",
        R"({"mesh": "m.obj", "dimension": "2"})"}) {
    auto r = arap::parseScenario(text, "bad.json");
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().message.find("bad.json: dimension"), std::string::npos)
        << r.error().message;
  }
}

}  // namespace

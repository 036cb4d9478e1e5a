// Tetrahedral ARAP: volumetric cotangent weights, the elements energy (one rotation per
// tetrahedron) and spokes over a tetrahedral mesh's edges, against a dense reference written
// from libigl's definitions (dense_reference.hpp), after 1, 10 and 100 plain iterations.
#include <random>

#include <gtest/gtest.h>

#include "arap/deformer.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/model.hpp"
#include "arap/multires.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "dense_reference.hpp"

namespace {

using arap::EnergyType;
using arap::WeightType;

// An nx × ny × nz block of unit cubes, each split into six tetrahedra around its main diagonal
// (Kuhn's split). `jitter` moves every vertex by up to that much (times the spacing) at random
// and `shear` slants x by y, so that some dihedral angles are obtuse and some weights negative.
arap::Mesh tetBlock(int nx, int ny, int nz, double jitter, double shear, unsigned seed = 7) {
  arap::Mesh m;
  const auto id = [&](int i, int j, int k) {
    return static_cast<std::uint32_t>((k * (ny + 1) + j) * (nx + 1) + i);
  };
  m.positions.resize((nx + 1) * (ny + 1) * (nz + 1), 3);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.positions.row(id(i, j, k)) << i + shear * j + u(rng), j + u(rng), k + u(rng);
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::vector<std::array<std::uint32_t, 4>> tets;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& perm : perms) {
          int c[3] = {i, j, k};
          std::array<std::uint32_t, 4> t{};
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[perm[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          tets.push_back(t);
        }
  m.tetrahedra.resize(static_cast<Eigen::Index>(tets.size()), 4);
  for (std::size_t t = 0; t < tets.size(); ++t)
    for (int c = 0; c < 4; ++c) m.tetrahedra(static_cast<Eigen::Index>(t), c) = tets[t][c];
  return m;
}

// Fixed: the x = min end; handle: the x = max end, moved and turned about a slanted axis.
arap::Constraints bendBlock(const arap::Mesh& m) {
  const double lo = m.positions.col(0).minCoeff(), hi = m.positions.col(0).maxCoeff();
  arap::Constraints c;
  arap::HandleGroup h;
  for (Eigen::Index v = 0; v < m.positions.rows(); ++v) {
    if (m.positions(v, 0) < lo + 0.25 * (hi - lo) / 4) c.fixed.push_back(v);
    if (m.positions(v, 0) > hi - 0.25 * (hi - lo) / 4) h.vertices.push_back(v);
  }
  h.transform.translate = {0.3, 0.8, -0.4};
  h.transform.axis = {0, 1, 1};
  h.transform.degrees = 50;
  h.transform.pivot = m.positions.colwise().mean().transpose();
  c.handles.push_back(h);
  return c;
}

double clamp(double w, WeightType type) {
  return type == WeightType::CotanClamped ? std::max(0.0, w) : w;
}

// The reference's rotation groups: per tetrahedron (elements) or per vertex (spokes).
test::DenseArap denseModel(const arap::Mesh& m, WeightType weights, EnergyType energy) {
  test::DenseArap d;
  d.rest = m.positions;
  const std::vector<double> c = test::dihedralWeights(m.positions, m.tetrahedra);
  if (energy == EnergyType::Elements) {
    for (Eigen::Index t = 0; t < m.tetrahedra.rows(); ++t) {
      std::vector<test::WeightedEdge> g;
      for (int k = 0; k < 6; ++k) {
        const double w = weights == WeightType::Uniform ? 1.0 : clamp(c[6 * t + k], weights);
        g.push_back({m.tetrahedra(t, test::kPairs[k][0]), m.tetrahedra(t, test::kPairs[k][1]), w});
      }
      d.groups.push_back(std::move(g));
    }
    return d;
  }
  // Spokes: w_ij = Σ_t c^t_ij, clamped after the sum.
  std::vector<test::WeightedEdge> contributions;
  for (Eigen::Index t = 0; t < m.tetrahedra.rows(); ++t)
    for (int k = 0; k < 6; ++k)
      contributions.push_back(
          {m.tetrahedra(t, test::kPairs[k][0]), m.tetrahedra(t, test::kPairs[k][1]), c[6 * t + k]});
  test::addSpokeGroups(d, m.positions.rows(), contributions, [&](double w) {
    return weights == WeightType::Uniform ? 1.0 : clamp(w, weights);
  });
  return d;
}

TEST(VolumeWeights, EqualTheDihedralAngleFormula) {
  const arap::Mesh m = tetBlock(2, 2, 2, 0.2, 0.4);
  std::vector<double> lib;
  arap::tetCotangents(m.positions, m.tetrahedra, lib);
  const std::vector<double> ref = test::dihedralWeights(m.positions, m.tetrahedra);
  ASSERT_EQ(lib.size(), ref.size());
  int negative = 0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    EXPECT_NEAR(lib[k], ref[k], 1e-12 * (1 + std::abs(ref[k]))) << "entry " << k;
    negative += ref[k] < 0;
  }
  EXPECT_GT(negative, 0) << "the jittered block should have obtuse dihedral angles";
  // The order of kTetEdges is the one the weights are listed in.
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(arap::kTetEdges[k][0], test::kPairs[k][0]);
    EXPECT_EQ(arap::kTetEdges[k][1], test::kPairs[k][1]);
  }
}

TEST(VolumeWeights, RegularTetrahedron) {
  // Every dihedral angle is acos(1/3), so c = l / (6 tan θ) = l / (6 · 2√2) for each edge.
  arap::Mesh m;
  m.positions.resize(4, 3);
  m.positions << 1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1;
  m.tetrahedra.resize(1, 4);
  m.tetrahedra << 0, 1, 2, 3;
  std::vector<double> c;
  arap::tetCotangents(m.positions, m.tetrahedra, c);
  const double l = std::sqrt(8.0);
  for (double w : c) EXPECT_NEAR(w, l / (6.0 * 2.0 * std::sqrt(2.0)), 1e-14);
}

TEST(VolumeModel, TopologyAndElementsComeFromTheTetrahedra) {
  const arap::Mesh m = tetBlock(2, 1, 1, 0.0, 0.0);
  const auto model = arap::buildModel(m, WeightType::Cotan, EnergyType::Elements);
  EXPECT_EQ(model.rotationCount(), m.tetCount());
  EXPECT_EQ(model.elements.corners, 4);
  EXPECT_EQ(model.elements.weights.size(), 6 * m.tetCount());
  // Every vertex lists exactly the tetrahedra that contain it.
  for (std::uint32_t v = 0; v < m.vertexCount(); ++v) {
    std::vector<std::uint32_t> expected;
    for (Eigen::Index t = 0; t < m.tetrahedra.rows(); ++t)
      if ((m.tetrahedra.row(t).array() == v).any()) expected.push_back(t);
    std::vector<std::uint32_t> listed(model.elements.ids.begin() + model.elements.offsets[v],
                                      model.elements.ids.begin() + model.elements.offsets[v + 1]);
    std::sort(listed.begin(), listed.end());
    EXPECT_EQ(listed, expected) << "vertex " << v;
  }
  // One-rings are the tetrahedra's edges: corner (0,0,0) and (1,1,1) of a cube share the
  // diagonal every Kuhn tetrahedron has.
  EXPECT_NE(model.topology.find(0, 1 + 3 * 1 + 6 * 1), UINT32_MAX);
  EXPECT_EQ(model.topology.componentCount, 1u);
  EXPECT_FALSE(arap::multiresRefusal(model).empty());
}

struct Case {
  WeightType weights;
  EnergyType energy;
};

class VolumeReference : public ::testing::TestWithParam<Case> {};

TEST_P(VolumeReference, PlainIterationsMatchTheDenseReference) {
  const auto [weights, energy] = GetParam();
  const arap::Mesh m = tetBlock(4, 2, 2, 0.2, 0.3);
  const arap::Constraints c = bendBlock(m);
  const auto model = arap::buildModel(m, weights, energy);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local, {.acceleration = arap::Acceleration::None});
  ASSERT_TRUE(d.setConstraints(c).ok());

  const test::DenseArap ref = denseModel(m, weights, energy);
  const auto mask = c.constrainedMask(m.vertexCount());
  Eigen::MatrixXd x = test::start(m, c);
  const double diagonal = arap::boundingBoxDiagonal(m.positions);
  int done = 0;
  for (int k : {1, 10, 100}) {
    for (; done < k; ++done) {
      x = test::iterate(ref, mask, x);
      d.iterate();
    }
    EXPECT_LT(test::maxDistance(d.positions(), x), 1e-9 * diagonal) << k << " iterations";
    EXPECT_NEAR(d.energy(), test::energy(ref, x), 1e-9 * std::abs(test::energy(ref, x)))
        << k << " iterations";
  }
  // It did bend: the pose is far from the start.
  EXPECT_GT(test::maxDistance(x, test::start(m, c)), 0.1);
}

INSTANTIATE_TEST_SUITE_P(TetWeightsAndEnergies, VolumeReference,
                         ::testing::Values(Case{WeightType::Cotan, EnergyType::Elements},
                                           Case{WeightType::CotanClamped, EnergyType::Elements},
                                           Case{WeightType::Uniform, EnergyType::Elements},
                                           Case{WeightType::Cotan, EnergyType::Spokes},
                                           Case{WeightType::CotanClamped, EnergyType::Spokes}));

TEST(Volume, ConvergedIsAFixedPointAndNoWorseThanAThousandPlainIterations) {
  const arap::Mesh m = tetBlock(4, 2, 2, 0.2, 0.3);
  const arap::Constraints c = bendBlock(m);
  const auto model = arap::buildModel(m, WeightType::Cotan, EnergyType::Elements);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer accelerated(model, *local);
  ASSERT_TRUE(accelerated.setConstraints(c).ok());
  accelerated.run(5000, 1e-12);
  ASSERT_TRUE(accelerated.converged());

  const test::DenseArap ref = denseModel(m, WeightType::Cotan, EnergyType::Elements);
  const double diagonal = arap::boundingBoxDiagonal(m.positions);
  const Eigen::MatrixXd x = accelerated.positions();
  const Eigen::MatrixXd next = test::iterate(ref, c.constrainedMask(m.vertexCount()), x);
  EXPECT_LT(test::maxDistance(next, x), 1e-8 * diagonal);

  auto plainStep = arap::makeCpuLocalStep(model);
  arap::Deformer plain(model, *plainStep, {.acceleration = arap::Acceleration::None});
  ASSERT_TRUE(plain.setConstraints(c).ok());
  for (int k = 0; k < 1000; ++k) plain.iterate();
  const double e1000 = plain.energy();
  EXPECT_LE(accelerated.energy(), e1000 + 1e-6 * std::abs(e1000));
}

TEST(Volume, RigidMotionHasZeroElementsEnergy) {
  const arap::Mesh m = tetBlock(3, 2, 2, 0.2, 0.3);
  arap::RigidTransform motion;
  motion.translate = {0.5, -1, 2};
  motion.axis = {1, 2, 3};
  motion.degrees = 70;
  arap::Positions moved = m.positions;
  for (Eigen::Index v = 0; v < moved.rows(); ++v)
    moved.row(v) = motion.apply(m.positions.row(v).transpose()).transpose();
  for (WeightType w : {WeightType::Cotan, WeightType::Uniform}) {
    const auto model = arap::buildModel(m, w, EnergyType::Elements);
    double scale = 0;
    for (double c : model.elements.weights) scale += std::abs(c);
    EXPECT_LT(arap::arapEnergy(model, moved), 1e-20 * scale);
    // A stretch is not rigid: the energy is well above round-off.
    arap::Positions stretched = m.positions;
    stretched.col(0) *= 1.1;
    EXPECT_GT(arap::arapEnergy(model, stretched), 1e-4 * scale);
  }
}

TEST(Volume, RotationsAreOnePerTetrahedron) {
  const arap::Mesh m = tetBlock(2, 2, 1, 0.1, 0.0);
  const auto model = arap::buildModel(m, WeightType::Cotan, EnergyType::Elements);
  auto local = arap::makeCpuLocalStep(model);
  arap::Rotations r;
  arap::Positions rhs;
  arap::Positions twisted = m.positions;
  for (Eigen::Index v = 0; v < twisted.rows(); ++v)
    twisted(v, 1) += 0.2 * twisted(v, 0) * twisted(v, 2);
  local->fit(twisted, {.rhs = &rhs, .rotations = &r});
  ASSERT_EQ(static_cast<std::size_t>(r.rows()), m.tetCount());
  ASSERT_EQ(static_cast<std::size_t>(rhs.rows()), m.vertexCount());
  const test::DenseArap ref = denseModel(m, WeightType::Cotan, EnergyType::Elements);
  const auto expected = test::fitAll(ref, twisted);
  for (Eigen::Index t = 0; t < r.rows(); ++t) {
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> rt(r.data() + 9 * t);
    EXPECT_LT((rt - expected[t]).norm(), 1e-12) << "tetrahedron " << t;
  }
}

TEST(VolumeScenario, EnergiesNotDefinedOnTetrahedraAreRefused) {
  const arap::Mesh m = tetBlock(2, 1, 1, 0.0, 0.0);
  arap::Scenario s;
  s.constraints = bendBlock(m);
  for (EnergyType e : {EnergyType::Spokes, EnergyType::Elements}) {
    s.energy = e;
    auto ok = arap::resolveDimension(s, m);
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_EQ(*ok, 3);
  }
  for (EnergyType e : {EnergyType::SpokesAndRims, EnergyType::SrArap}) {
    s.energy = e;
    auto bad = arap::resolveDimension(s, m);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("not defined on a tetrahedral mesh"), std::string::npos)
        << bad.error().message;
  }
  s.energy = EnergyType::Elements;
  s.dimension = 2;
  auto bad = arap::resolveDimension(s, m);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("dimension 2 on a tetrahedral mesh"), std::string::npos);
}

// arap deform reads a tetrahedral mesh and gives the library's plain iterations; an energy the
// mesh does not support exits 2 with one line naming it.
TEST(VolumeCli, DeformMatchesTheLibraryAndRefusesRims) {
  test::TempDir dir;
  const arap::Mesh m = tetBlock(4, 2, 2, 0.2, 0.3);
  ASSERT_TRUE(arap::writeMesh(dir / "block.mesh", m).ok());
  arap::Scenario s;
  s.mesh = (dir / "block.mesh").string();
  s.energy = EnergyType::Elements;
  s.constraints = bendBlock(m);
  test::writeText(dir / "bend.json", arap::toJson(s));
  const auto r = test::runCli("deform '" + (dir / "bend.json").string() +
                              "' --iterations 30 --tolerance 0 --accel none --backend cpu -o '" +
                              (dir / "out.obj").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  auto out = arap::readMesh(dir / "out.obj");
  ASSERT_TRUE(out.ok()) << out.error().message;
  ASSERT_EQ(out->vertexCount(), m.vertexCount());

  const auto model = arap::buildModel(m, WeightType::Cotan, EnergyType::Elements);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local, {.acceleration = arap::Acceleration::None});
  ASSERT_TRUE(d.setConstraints(s.constraints).ok());
  for (int k = 0; k < 30; ++k) d.iterate();
  EXPECT_LT(test::maxDistance(out->positions, d.positions()),
            1e-9 * arap::boundingBoxDiagonal(m.positions));

  s.energy = EnergyType::SpokesAndRims;
  test::writeText(dir / "rims.json", arap::toJson(s));
  const auto bad = test::runCli("deform '" + (dir / "rims.json").string() + "' --backend cpu -o '" +
                                (dir / "rims.obj").string() + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("spokes_and_rims is not defined on a tetrahedral mesh"), std::string::npos)
      << bad.err;
}

}  // namespace

// The GPU local step on tetrahedral and planar models (issue 21) against the CPU step: the
// elements energy (one rotation per tetrahedron or triangle), spokes over a tetrahedral mesh's
// edges, and the planar fit (rotations about z) of every energy that has one.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/model.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/gpu/gpu_local_step.hpp"
#include "gpu/fit_measures.hpp"
#include "gpu/gpu_test_support.hpp"

namespace {

using arap::ArapModel;
using arap::EnergyType;
using arap::Positions;
using arap::Rotations;
using arap::WeightType;

// ‖R_gpu − R_cpu‖_F per rotation, and ‖b_gpu − b_cpu‖ relative to the largest |b_i|.
constexpr double kTolerance = 1e-5;
// A float covariance carries a relative error of a few ε_float = 6e-8, which the closest
// rotation amplifies by the fit's conditioning κ (see test::fitConditioning). Above κ = 10 (in the
// stretched mirror image, the tetrahedral spokes of some boundary vertices reach ~165), 1e-5 is
// out of float's reach and a rotation's bound is this times κ.
constexpr double kFloatAmplification = 1e-6;

// The generated tetrahedral bar (nx × ny × nz cells of six tetrahedra) with every vertex moved
// by up to `jitter` of the smallest cell side, so that no two elements have the same shape.
arap::Mesh jitteredBar(int nx, int ny, int nz, double jitter, std::uint32_t seed = 3) {
  arap::Mesh bar = arap::makeTetBar(nx, ny, nz);
  const Eigen::Vector3d extent =
      bar.positions.colwise().maxCoeff() - bar.positions.colwise().minCoeff();
  const double cell = std::min({extent.x() / nx, extent.y() / ny, extent.z() / nz});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter * cell, jitter * cell);
  for (Eigen::Index i = 0; i < bar.positions.rows(); ++i)
    for (int c = 0; c < 3; ++c) bar.positions(i, c) += u(rng);
  return bar;
}

// An (n+1)² grid of triangles in the plane z = `height`, its vertices jittered in the plane.
arap::Mesh planarGrid(int n, double height, std::uint32_t seed = 5) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.2 / n, 0.2 / n);
  arap::Mesh m;
  const int side = n + 1;
  m.positions.resize(side * side, 3);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x)
      m.positions.row(y * side + x) << double(x) / n + u(rng), double(y) / n + u(rng), height;
  m.triangles.resize(2 * n * n, 3);
  Eigen::Index f = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const auto a = static_cast<std::uint32_t>(y * side + x), b = a + 1, c = a + side, d = c + 1;
      m.triangles.row(f++) << a, b, d;
      m.triangles.row(f++) << a, d, c;
    }
  return m;
}

Eigen::Vector3d centre(const Positions& p) {
  return 0.5 * (p.colwise().minCoeff() + p.colwise().maxCoeff()).transpose();
}

// A twist about z growing along x, a bend and a stretch; in-plane when `planar`.
Positions twisted(const Positions& rest, bool planar) {
  const Eigen::Vector3d mid = centre(rest);
  const double extent = (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).maxCoeff();
  Positions q(rest.rows(), 3);
  for (Eigen::Index i = 0; i < rest.rows(); ++i) {
    Eigen::Vector3d x = rest.row(i).transpose() - mid;
    const double turn = 1.5 * x.x() / extent;
    Eigen::Vector3d y = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()) * x;
    y.x() *= 1.2;
    if (planar)
      y.y() += 0.4 * x.x() * x.x() / extent;
    else
      y = Eigen::AngleAxisd(x.z() / extent, Eigen::Vector3d::UnitX()) * y;
    q.row(i) = (y + mid).transpose();
  }
  return q;
}

// The same rotated as a whole by `angle` about `axis`, plus normal noise of `noise`.
Positions moved(const Positions& p, const Eigen::Vector3d& axis, double angle, double noise,
                std::uint32_t seed = 11) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, noise);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  Positions q = p * r.transpose();
  if (noise > 0)
    for (Eigen::Index i = 0; i < q.rows(); ++i)
      for (int c = 0; c < 3; ++c) q(i, c) += g(rng);
  return q;
}

struct Fits {
  Positions rhs;
  Rotations rotations;
  double energy = 0;
};

Fits fitWith(arap::LocalStep& step, const Positions& current) {
  Fits f;
  step.fit(current, {&f.rhs, &f.rotations, &f.energy});
  return f;
}

// GPU against CPU on the same sequence of poses, each step keeping its own warm starts.
void expectAgreement(const ArapModel& model, arap::LocalStep& gpu, arap::LocalStep& cpu,
                     const Positions& current, const std::string& what) {
  const Fits c = fitWith(cpu, current), g = fitWith(gpu, current);
  ASSERT_EQ(g.rotations.rows(), static_cast<Eigen::Index>(model.rotationCount())) << what;
  ASSERT_EQ(c.rotations.rows(), g.rotations.rows()) << what;
  ASSERT_EQ(g.rhs.rows(), c.rhs.rows()) << what;
  // The rotations: within kTolerance, or kFloatAmplification κ_r where that is larger.
  double rotation = 0, excess = 0, rhs = 0, rhsScale = 0, worstConditioning = 0, maxKappa = 0;
  Eigen::Index worst = 0;
  for (Eigen::Index r = 0; r < c.rotations.rows(); ++r) {
    const double e = (g.rotations.row(r) - c.rotations.row(r)).norm();
    const double kappa = test::fitConditioning(test::fitCovariance(model, current, std::size_t(r)));
    rotation = std::max(rotation, e);
    maxKappa = std::max(maxKappa, kappa);
    const double over = e / std::max(kTolerance, kFloatAmplification * kappa);
    if (over > excess) excess = over, worst = r, worstConditioning = kappa;
  }
  for (Eigen::Index i = 0; i < c.rhs.rows(); ++i) {
    rhs = std::max(rhs, (g.rhs.row(i) - c.rhs.row(i)).norm());
    rhsScale = std::max(rhsScale, c.rhs.row(i).norm());
  }
  EXPECT_LT(excess, 1.0) << what << ": rotation " << worst << ", conditioning "
                         << worstConditioning;
  EXPECT_LT(rhs, kTolerance * rhsScale) << what;
  const double scale = test::energyScale(model, current);
  EXPECT_NEAR(g.energy, c.energy, kTolerance * c.energy + 1e-6 * scale) << what;
  std::printf("%-30s max |R_gpu - R_cpu|_F %.1e (max κ %.0f)  rhs %.1e  energy cpu %.6e gpu %.6e\n",
              what.c_str(), rotation, maxKappa, rhs / std::max(rhsScale, 1e-300), c.energy,
              g.energy);
}

class GpuVolumeTest : public test::GpuTest {
 protected:
  std::unique_ptr<engine::GpuLocalStep> makeStep(const ArapModel& model) {
    auto step = engine::GpuLocalStep::create(context(), model);
    EXPECT_TRUE(step.ok()) << (step.ok() ? "" : step.error().message);
    return step.ok() ? std::move(step.value()) : nullptr;
  }
};

// Rest, a rigid turn (all rotations equal), a smooth twist, a stretched mirror image and a noisy
// turn, in that order: the warm starts carry from one to the next. The mirror puts every fit in
// the reflection case; it is stretched unequally along the axes because a plain mirror image of
// a nearly isotropic element or one-ring has two equally close rotations (σ2 = σ3), of which
// float and double may pick either.
void comparePoses(const ArapModel& model, arap::LocalStep& gpu, arap::LocalStep& cpu,
                  const std::string& name, bool planar) {
  const Positions& rest = model.rest.positions;
  const Eigen::Vector3d axis = planar ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(1, 2, 3);
  const double diagonal = arap::boundingBoxDiagonal(rest);
  const Positions mirror = rest * Eigen::Vector3d(1.6, -1, planar ? 1 : 0.6).asDiagonal();
  expectAgreement(model, gpu, cpu, rest, name + " rest");
  expectAgreement(model, gpu, cpu, moved(rest, axis, 2.0, 0), name + " turned");
  expectAgreement(model, gpu, cpu, twisted(rest, planar), name + " twisted");
  expectAgreement(model, gpu, cpu, mirror, name + " mirrored");
  expectAgreement(model, gpu, cpu, moved(twisted(rest, planar), axis, -1.0, 3e-3 * diagonal),
                  name + " twisted, noisy");
}

TEST_F(GpuVolumeTest, TetrahedralElementsAgreeWithTheCpu) {
  const ArapModel model =
      arap::buildModel(jitteredBar(12, 4, 4, 0.15), WeightType::Cotan, EnergyType::Elements);
  ASSERT_EQ(model.elements.corners, 4);
  ASSERT_EQ(model.rotationCount(), 6u * 12 * 4 * 4);
  auto gpu = makeStep(model);
  ASSERT_TRUE(gpu);
  comparePoses(model, *gpu, *arap::makeCpuLocalStep(model), "tet elements", false);
}

// Spokes over a tetrahedral mesh's edges needs nothing of its own on the GPU: the model's
// one-rings and volumetric weights take the surface's place.
TEST_F(GpuVolumeTest, TetrahedralSpokesAgreeWithTheCpu) {
  const ArapModel model =
      arap::buildModel(jitteredBar(12, 4, 4, 0.15), WeightType::Cotan, EnergyType::Spokes);
  ASSERT_EQ(model.rotationCount(), model.rest.vertexCount());
  auto gpu = makeStep(model);
  ASSERT_TRUE(gpu);
  comparePoses(model, *gpu, *arap::makeCpuLocalStep(model), "tet spokes", false);
}

// Surface triangles as elements (not planar): the three-corner variant of the element pass.
TEST_F(GpuVolumeTest, TriangleElementsAgreeWithTheCpu) {
  arap::Mesh surface = jitteredBar(8, 3, 3, 0.1);
  surface.tetrahedra.resize(0, 4);  // its boundary alone: a closed, curved surface
  const ArapModel model =
      arap::buildModel(std::move(surface), WeightType::Cotan, EnergyType::Elements);
  ASSERT_EQ(model.elements.corners, 3);
  auto gpu = makeStep(model);
  ASSERT_TRUE(gpu);
  comparePoses(model, *gpu, *arap::makeCpuLocalStep(model), "triangle elements", false);
}

class PlanarEnergies : public GpuVolumeTest, public ::testing::WithParamInterface<EnergyType> {};

TEST_P(PlanarEnergies, AgreeWithTheCpuAndTurnAboutZ) {
  const ArapModel model = arap::buildModel(planarGrid(16, 0.5), WeightType::Cotan, GetParam(),
                                           arap::kDefaultSrAlpha, 2);
  ASSERT_EQ(model.dimension, 2);
  auto gpu = makeStep(model);
  ASSERT_TRUE(gpu);
  const std::string name = "planar " + std::string(arap::toString(GetParam()));
  // sr_arap's fits depend on the last ones: one CPU step keeps the history the GPU step has.
  auto cpu = arap::makeCpuLocalStep(model);
  comparePoses(model, *gpu, *cpu, name, true);
  // Lifted out of its plane, a pose still gets rotations about z only: a fit of the full 3×3
  // covariance would tilt them.
  Positions lifted = twisted(model.rest.positions, true);
  for (Eigen::Index i = 0; i < lifted.rows(); ++i)
    lifted(i, 2) += 0.3 * lifted(i, 0) * lifted(i, 1);
  expectAgreement(model, *gpu, *cpu, lifted, name + " lifted");
  const Fits g = fitWith(*gpu, lifted);
  double tilt = 0;
  for (Eigen::Index r = 0; r < g.rotations.rows(); ++r)
    tilt = std::max({tilt, std::abs(g.rotations(r, 8) - 1), std::abs(g.rotations(r, 2)),
                     std::abs(g.rotations(r, 5)), std::abs(g.rotations(r, 6)),
                     std::abs(g.rotations(r, 7))});
  EXPECT_LT(tilt, 1e-6) << name;
}

std::string energyName(const ::testing::TestParamInfo<EnergyType>& param) {
  return std::string(arap::toString(param.param));
}

INSTANTIATE_TEST_SUITE_P(Energies, PlanarEnergies,
                         ::testing::Values(EnergyType::Spokes, EnergyType::SpokesAndRims,
                                           EnergyType::SrArap, EnergyType::Elements),
                         energyName);

// `arap deform --backend gpu` on a tetrahedral scenario: the same pose as the CPU's after the
// same plain iterations, within what a float local step moves it.
TEST_F(GpuVolumeTest, CliDeformsATetrahedralScenarioOnTheGpuAsOnTheCpu) {
  if (std::string(ARAP_CLI).empty()) GTEST_SKIP() << "built without the arap tool";
  test::TempDir dir;
  const arap::Mesh bar = jitteredBar(12, 3, 3, 0.1);
  ASSERT_TRUE(arap::writeMesh(dir / "bar.mesh", bar).ok());
  for (EnergyType energy : {EnergyType::Elements, EnergyType::Spokes}) {
    arap::Scenario scenario = arap::makeBendScenario(bar);
    scenario.name = "bar";
    scenario.mesh = "bar.mesh";
    scenario.energy = energy;
    const std::string json = (dir / "bar.json").string();
    test::writeText(json, arap::toJson(scenario));
    arap::Mesh poses[2];
    for (int gpu = 0; gpu < 2; ++gpu) {
      // OBJ: every vertex, and the boundary surface.
      const std::string out = (dir / (gpu ? "gpu.obj" : "cpu.obj")).string();
      const std::string report = (dir / "report.json").string();
      const auto r = test::runCli(
          "deform '" + json + "' --iterations 30 --tolerance 0 --accel none" + " --backend " +
          (gpu ? "gpu" : "cpu") + " -o '" + out + "' --report '" + report + "'");
      ASSERT_EQ(r.status, 0) << r.err;
      const auto said = nlohmann::json::parse(test::readText(report));
      EXPECT_EQ(said["backend"], gpu ? "gpu" : "cpu");
      EXPECT_EQ(said["energy_type"], arap::toString(energy));
      auto read = arap::readMesh(out);
      ASSERT_TRUE(read.ok()) << read.error().message;
      poses[gpu] = std::move(read.value());
    }
    ASSERT_EQ(poses[0].vertexCount(), bar.vertexCount());
    ASSERT_EQ(poses[1].vertexCount(), bar.vertexCount());
    const Positions &cpu = poses[0].positions, &gpu = poses[1].positions;
    const double moved = (cpu - bar.positions).rowwise().norm().maxCoeff();
    const double apart = (gpu - cpu).rowwise().norm().maxCoeff();
    const double diagonal = arap::boundingBoxDiagonal(cpu);
    EXPECT_GT(moved, 0.05 * diagonal) << "the bend moved the handle";
    EXPECT_LT(apart, 1e-5 * diagonal) << arap::toString(energy);
    std::printf("tet bar %s, 30 iterations: max |x_gpu - x_cpu| %.1e of the diagonal\n",
                std::string(arap::toString(energy)).c_str(), apart / diagonal);
  }
}

}  // namespace

#include "engine/gpu/gpu_local_step.hpp"

#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "arap/deformer.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/gpu/buffer.hpp"
#include "engine/gpu/device_mesh.hpp"
#include "gpu/fit_measures.hpp"
#include "gpu/gpu_test_support.hpp"

namespace {

using arap::ArapModel;
using arap::EnergyType;
using arap::Positions;
using arap::Rotations;
using arap::WeightType;

constexpr double kRotationTolerance = 1e-4;  // ‖R_gpu − R_cpu‖_F, every vertex
constexpr double kRhsTolerance = 1e-4;       // relative to the largest |b_i|
constexpr double kEnergyTolerance = 1e-4;    // relative
// Float covariances carry a relative error of a few ε_float = 6e-8, which the closest rotation
// amplifies by the fit's conditioning κ (see test::fitConditioning). Where κ > 100 (one-rings of
// thin slivers, nearly collinear), 1e-4 is out of reach in float and the bound is this times κ.
constexpr double kFloatAmplification = 1e-6;

struct Comparison {
  double rotation = 0;  // max_i ‖R_gpu − R_cpu‖_F
  std::size_t worstVertex = 0;
  double conditioning = 0;  // of the worst vertex's fit
  double excess = 0;        // max_i ‖R_gpu − R_cpu‖_F / max(1e-4, kFloatAmplification κ_i)
  std::size_t illConditioned = 0;  // vertices with κ_i > 100
  double maxConditioning = 0;
  double rhs = 0;  // max_i ‖b_gpu − b_cpu‖ / max_i ‖b_cpu‖
  double energyCpu = 0, energyGpu = 0;
  double energyScale = 0;  // Σ |w| ‖e‖² over the energy's terms: the size of a float error
};

// One fit of each step on `current`, compared. `cpu` null: a fresh CPU step (for energies whose
// result does not depend on earlier fits).
Comparison compare(const ArapModel& model, arap::LocalStep& gpu, const Positions& current,
                   arap::LocalStep* cpu = nullptr) {
  Positions rhsCpu, rhsGpu;
  Rotations rotCpu, rotGpu;
  Comparison c;
  (cpu ? *cpu : *arap::makeCpuLocalStep(model)).fit(current, {&rhsCpu, &rotCpu, &c.energyCpu});
  gpu.fit(current, {&rhsGpu, &rotGpu, &c.energyGpu});
  double bMax = 0;
  for (Eigen::Index i = 0; i < rotCpu.rows(); ++i) {
    double e = (rotGpu.row(i) - rotCpu.row(i)).norm();
    double kappa = test::fitConditioning(test::fitCovariance(model, current, std::size_t(i)));
    if (e > c.rotation) {
      c.rotation = e;
      c.worstVertex = static_cast<std::size_t>(i);
      c.conditioning = kappa;
    }
    if (kappa > 100) ++c.illConditioned;
    c.maxConditioning = std::max(c.maxConditioning, kappa);
    c.excess = std::max(c.excess, e / std::max(kRotationTolerance, kFloatAmplification * kappa));
    c.rhs = std::max(c.rhs, (rhsGpu.row(i) - rhsCpu.row(i)).norm());
    bMax = std::max(bMax, rhsCpu.row(i).norm());
  }
  c.rhs /= std::max(bMax, 1e-300);
  c.energyScale = test::energyScale(model, current);
  return c;
}

enum class Bound {
  Strict,       // 1e-4 at every vertex
  Conditioned,  // 1e-4, or kFloatAmplification κ_i where that is larger
};

void expectAgreement(const Comparison& c, const std::string& what, Bound bound = Bound::Strict) {
  if (bound == Bound::Strict) {
    EXPECT_LT(c.rotation, kRotationTolerance)
        << what << ": worst vertex " << c.worstVertex << ", conditioning " << c.conditioning;
    EXPECT_LT(c.rhs, kRhsTolerance) << what;
  } else {
    EXPECT_LT(c.excess, 1.0) << what << ": worst vertex " << c.worstVertex << ", error "
                             << c.rotation << ", conditioning " << c.conditioning;
    EXPECT_LT(c.rhs, std::max(kRhsTolerance, kFloatAmplification * c.maxConditioning)) << what;
  }
  // Float terms carry an absolute error of about 1e-7 of the energy's scale.
  EXPECT_NEAR(c.energyGpu, c.energyCpu, kEnergyTolerance * c.energyCpu + 1e-6 * c.energyScale)
      << what;
}

class GpuLocalStepTest : public test::GpuTest {
 protected:
  std::unique_ptr<engine::GpuLocalStep> makeStep(const ArapModel& model) {
    auto step = engine::GpuLocalStep::create(context(), model);
    EXPECT_TRUE(step.ok()) << (step.ok() ? "" : step.error().message);
    return step.ok() ? std::move(step.value()) : nullptr;
  }
};

// ---------------------------------------------------------------------------------------------
// Shared scenarios: their meshes at rest, mirrored, under a smooth twist, and part-way through
// the scenario's own deformation.

struct LoadedScenario {
  std::string name;
  arap::Scenario scenario;
  ArapModel model;
};

std::vector<std::filesystem::path> scenarioFiles() {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(test::sharedDir() / "scenarios"))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

LoadedScenario load(const std::filesystem::path& file, EnergyType energy) {
  auto scenario = arap::loadScenario(file);
  EXPECT_TRUE(scenario.ok()) << file;
  auto meshPath = arap::resolveMeshPath(scenario.value(), file, test::sharedDir());
  EXPECT_TRUE(meshPath.ok()) << file;
  auto mesh = arap::readMesh(meshPath.value());
  EXPECT_TRUE(mesh.ok()) << meshPath.value();
  return {scenario->name, scenario.value(),
          arap::buildModel(std::move(mesh.value()), scenario->weights, energy)};
}

Positions twisted(const Positions& rest) {
  // A twist about z growing along z, a bend, and a non-uniform stretch: every vertex turns.
  Eigen::Vector3d lo = rest.colwise().minCoeff(), hi = rest.colwise().maxCoeff();
  const double extent = (hi - lo).maxCoeff();
  Positions p(rest.rows(), 3);
  for (Eigen::Index i = 0; i < rest.rows(); ++i) {
    Eigen::Vector3d x = rest.row(i).transpose() - 0.5 * (lo + hi);
    double a = 1.5 * x.z() / extent;
    Eigen::Vector3d y = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * x;
    y.y() += 0.3 * x.x() * x.x() / extent;
    y.x() *= 1.2;
    p.row(i) = y.transpose();
  }
  return p;
}

Positions mirrored(const Positions& rest) {
  Positions p = rest;
  p.col(0) = -p.col(0);  // every covariance has det < 0: the reflection case everywhere
  return p;
}

std::string energyName(const ::testing::TestParamInfo<EnergyType>& param) {
  return std::string(arap::toString(param.param));
}

class ScenarioMeshes : public GpuLocalStepTest, public ::testing::WithParamInterface<EnergyType> {};

TEST_P(ScenarioMeshes, RotationsRhsAndEnergyAgreeWithTheCpu) {
  ARAP_REQUIRE_SHARED();
  for (const auto& file : scenarioFiles()) {
    auto s = load(file, GetParam());
    auto step = makeStep(s.model);
    ASSERT_TRUE(step);
    const Positions& rest = s.model.rest.positions;
    // Part-way through the scenario's own edit (CPU iterations).
    auto cpu = arap::makeCpuLocalStep(s.model);
    arap::Deformer deformer(s.model, *cpu);
    ASSERT_TRUE(deformer.setConstraints(s.scenario.constraints).ok());
    deformer.run(3, 0);
    const std::pair<const char*, Positions> poses[] = {{"rest", rest},
                                                       {"twisted", twisted(rest)},
                                                       {"mirrored", mirrored(rest)},
                                                       {"deformed", deformer.positions()}};
    for (const auto& [pose, positions] : poses) {
      auto c = compare(s.model, *step, positions);
      expectAgreement(c, s.name + " " + pose);
      std::printf("%-20s %-9s max |R_gpu - R_cpu|_F %.2e  rhs %.2e  energy %.3e\n", s.name.c_str(),
                  pose, c.rotation, c.rhs,
                  std::abs(c.energyGpu - c.energyCpu) / std::max(c.energyCpu, 1e-300));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Energies, ScenarioMeshes,
                         ::testing::Values(EnergyType::Spokes, EnergyType::SpokesAndRims),
                         energyName);

// ---------------------------------------------------------------------------------------------
// Near-degenerate one-rings, built here.

// An (n+1)² grid in the plane z = 0 spanning `size`, optionally with z noise of `bump` and one
// vertex that no face uses (an isolated vertex: zero covariance).
arap::Mesh grid(int n, double size, double bump, bool isolated, std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  arap::Mesh m;
  const int side = n + 1;
  m.positions.resize(side * side + (isolated ? 1 : 0), 3);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x)
      m.positions.row(y * side + x) << size * x / n, size * y / n, bump * size * u(rng);
  if (isolated) m.positions.row(side * side) << 0.5 * size, 0.5 * size, size;
  m.triangles.resize(2 * n * n, 3);
  int f = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      std::uint32_t a = y * side + x, b = a + 1, c = a + side, d = c + 1;
      m.triangles.row(f++) << a, b, d;
      m.triangles.row(f++) << a, d, c;
    }
  return m;
}

// A fan around vertex 0 whose rim is squashed towards a line by `squash` (1: regular; small:
// thin triangles, a nearly rank-1 one-ring).
arap::Mesh fan(int spokes, double squash) {
  arap::Mesh m;
  m.positions.resize(spokes + 1, 3);
  m.positions.row(0) << 0, 0, 0;
  for (int k = 0; k < spokes; ++k) {
    double a = 2 * M_PI * k / spokes;
    m.positions.row(k + 1) << std::cos(a), squash * std::sin(a), 0.0;
  }
  m.triangles.resize(spokes, 3);
  for (int k = 0; k < spokes; ++k)
    m.triangles.row(k) << 0, std::uint32_t(k + 1), std::uint32_t((k + 1) % spokes + 1);
  return m;
}

Positions rigidlyMoved(const Positions& p, const Eigen::Matrix3d& r, double noise,
                       std::uint32_t seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Positions q = p * r.transpose();
  for (Eigen::Index i = 0; i < q.rows(); ++i)
    for (int c = 0; c < 3; ++c) q(i, c) += noise * g(rng);
  return q;
}

class DegenerateOneRings : public GpuLocalStepTest,
                           public ::testing::WithParamInterface<EnergyType> {};

TEST_P(DegenerateOneRings, AgreeWithTheCpu) {
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d flip = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  struct Case {
    std::string name;
    arap::Mesh mesh;
    Bound bound = Bound::Strict;
  };
  std::vector<Case> cases;
  cases.push_back({"flat grid", grid(8, 1.0, 0.0, false)});
  cases.push_back({"flat grid, isolated vertex", grid(6, 1.0, 0.0, true)});
  cases.push_back({"nearly flat grid", grid(8, 1.0, 1e-4, false)});
  cases.push_back({"tiny flat grid", grid(5, 1e-3, 0.0, false)});
  cases.push_back({"large grid", grid(5, 1e3, 1e-3, false)});
  cases.push_back({"flat fan", fan(7, 1.0)});
  cases.push_back({"squashed fan 0.2", fan(8, 0.2)});
  // Thin slivers: κ up to 1e4, beyond what float reaches at 1e-4.
  for (double squash : {0.05, 0.02, 0.01})
    cases.push_back({"squashed fan " + std::to_string(squash), fan(8, squash), Bound::Conditioned});
  for (auto weights : {WeightType::Uniform, WeightType::CotanClamped}) {
    for (const auto& c : cases) {
      auto model = arap::buildModel(c.mesh, weights, GetParam());
      auto step = makeStep(model);
      ASSERT_TRUE(step);
      const Positions& rest = model.rest.positions;
      const std::string name = c.name + (weights == WeightType::Uniform ? " uniform" : " cotan");
      const double noise = 1e-2 * rest.norm() / std::sqrt(double(rest.size()));
      expectAgreement(compare(model, *step, rest), name + " rest", c.bound);
      expectAgreement(compare(model, *step, rigidlyMoved(rest, turn, 0.0)), name + " turned",
                      c.bound);
      expectAgreement(compare(model, *step, rigidlyMoved(rest, turn * flip, 0.0)),
                      name + " mirrored", c.bound);
      expectAgreement(compare(model, *step, rigidlyMoved(rest, turn, noise)), name + " noisy",
                      c.bound);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Energies, DegenerateOneRings,
                         ::testing::Values(EnergyType::Spokes, EnergyType::SpokesAndRims),
                         energyName);

// ---------------------------------------------------------------------------------------------
// Whole deformations.

double relativeRms(const Positions& a, const Positions& b) {
  return std::sqrt((a - b).squaredNorm() / static_cast<double>(a.rows())) /
         arap::boundingBoxDiagonal(b);
}

TEST_F(GpuLocalStepTest, ScenarioDeformationsMatchTheCpu) {
  ARAP_REQUIRE_SHARED();
  for (const auto& file : scenarioFiles()) {
    auto s = load(file, EnergyType::Spokes);
    auto cpu = arap::makeCpuLocalStep(s.model);
    auto gpu = makeStep(s.model);
    ASSERT_TRUE(gpu);
    arap::Deformer onCpu(s.model, *cpu), onGpu(s.model, *gpu);
    ASSERT_TRUE(onCpu.setConstraints(s.scenario.constraints).ok());
    onGpu.setSystem(onCpu.system(), s.scenario.constraints);
    const int iterations = std::min(s.scenario.iterations, 100);
    auto statsCpu = onCpu.run(iterations, 0);
    auto statsGpu = onGpu.run(iterations, 0);
    double rms = relativeRms(onGpu.positions(), onCpu.positions());
    EXPECT_LT(rms, 1e-4) << s.name;
    EXPECT_NEAR(statsGpu.back().energy, statsCpu.back().energy, 1e-4 * statsCpu.back().energy)
        << s.name;
    std::printf("%s: %d iterations, RMS/diagonal %.2e, energy cpu %.10g gpu %.10g\n",
                s.name.c_str(), iterations, rms, statsCpu.back().energy, statsGpu.back().energy);
  }
}

// ---------------------------------------------------------------------------------------------
// sr_arap: each fit depends on the rotations of the one before, so the steps are compared over a
// sequence of fits, each side keeping its own history.

// sr_arap's fit in double, straight from the definition (shared scenarios README): the
// expected result, independent of either step's code.
class SrArapReference final : public arap::LocalStep {
 public:
  explicit SrArapReference(const ArapModel& model) : model_(model) {
    previous_.resize(static_cast<Eigen::Index>(model.rest.vertexCount()), 9);
    for (Eigen::Index i = 0; i < previous_.rows(); ++i)
      previous_.row(i) << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  }
  std::string name() const override { return "sr_arap reference"; }
  void fit(const Positions& q, const arap::FitRequest& out) override {
    using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    const auto& t = model_.topology;
    const Positions& p = model_.rest.positions;
    const auto n = static_cast<Eigen::Index>(t.vertexCount());
    Rotations rot(n, 9);
    for (std::uint32_t i = 0; i < n; ++i) {
      Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
      for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
        const std::uint32_t j = t.neighbors[k];
        s += model_.edgeWeights[k] * (p.row(i) - p.row(j)).transpose() * (q.row(i) - q.row(j));
        s += model_.rotationSmoothing[i] * RowMat(previous_.row(j).data()).transpose();
      }
      RowMat r = arap::closestRotation(s);
      rot.row(i) = Eigen::Map<const Eigen::Matrix<double, 1, 9>>(r.data());
    }
    double energy = 0;
    if (out.rhs) out.rhs->resize(n, 3);
    for (std::uint32_t i = 0; i < n; ++i) {
      const RowMat ri(rot.row(i).data());
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
        const std::uint32_t j = t.neighbors[k];
        const double w = model_.edgeWeights[k];
        const RowMat rj(rot.row(j).data());
        const Eigen::Vector3d e = (p.row(i) - p.row(j)).transpose();
        b += 0.5 * w * (ri + rj) * e;
        energy += w * ((q.row(i) - q.row(j)).transpose() - ri * e).squaredNorm() +
                  model_.rotationSmoothing[i] * (ri - rj).squaredNorm();
      }
      if (out.rhs) out.rhs->row(i) = b.transpose();
    }
    if (out.rotations) *out.rotations = rot;
    if (out.energy) *out.energy = energy;
    previous_ = rot;
  }

 private:
  const ArapModel& model_;
  Rotations previous_;
};

TEST_F(GpuLocalStepTest, SrArapFitsFollowTheRotationHistory) {
  ARAP_REQUIRE_SHARED();
  for (const auto& file : scenarioFiles()) {
    const auto spokes = load(file, EnergyType::Spokes);
    // CGAL's α and a large one, where the smoothing term dominates the covariance.
    for (double alpha : {arap::kDefaultSrAlpha, 1.0}) {
      const ArapModel model =
          arap::buildModel(spokes.model.rest, spokes.scenario.weights, EnergyType::SrArap, alpha);
      auto gpu = makeStep(model);
      ASSERT_TRUE(gpu);
      auto onGpu = makeStep(model);
      ASSERT_TRUE(onGpu);
      // Each step beside its own reference, so that every history starts at the identity.
      SrArapReference reference(model), referenceOfCpu(model);
      auto cpu = arap::makeCpuLocalStep(model);
      // The poses a deformation goes through: sr_arap iterations of the scenario.
      arap::Deformer deformer(model, *onGpu);
      ASSERT_TRUE(deformer.setConstraints(spokes.scenario.constraints).ok());
      for (int fit = 0; fit < 4; ++fit) {
        const Positions pose = deformer.positions();
        const std::string what =
            spokes.name + " alpha " + std::to_string(alpha) + " fit " + std::to_string(fit);
        const auto c = compare(model, *gpu, pose, &reference);
        expectAgreement(c, what + " gpu");
        std::printf("%-20s alpha %.2f fit %d: |R_gpu - R_ref|_F %.2e rhs %.2e energy %.3e\n",
                    spokes.name.c_str(), alpha, fit, c.rotation, c.rhs,
                    std::abs(c.energyGpu - c.energyCpu) / std::max(c.energyCpu, 1e-300));
        // The CPU step implements the same definition, in double.
        const auto d = compare(model, *cpu, pose, &referenceOfCpu);
        EXPECT_LT(d.rotation, 1e-7) << what << " cpu";
        EXPECT_NEAR(d.energyGpu, d.energyCpu, 1e-9 * d.energyCpu + 1e-12) << what << " cpu";
        deformer.iterate();
      }
    }
  }
}

TEST_F(GpuLocalStepTest, SrArapWithoutSmoothingIsSpokes) {
  ARAP_REQUIRE_SHARED();
  const auto s = load(scenarioFiles().front(), EnergyType::Spokes);
  const ArapModel sr = arap::buildModel(s.model.rest, s.scenario.weights, EnergyType::SrArap, 0.0);
  auto spokes = makeStep(s.model), smooth = makeStep(sr);
  ASSERT_TRUE(spokes && smooth);
  const Positions pose = twisted(s.model.rest.positions);
  Positions rhsA, rhsB;
  Rotations rotA, rotB;
  double energyA = 0, energyB = 0;
  for (int fit = 0; fit < 2; ++fit) {
    spokes->fit(pose, {&rhsA, &rotA, &energyA});
    smooth->fit(pose, {&rhsB, &rotB, &energyB});
    EXPECT_EQ(rhsA, rhsB);
    EXPECT_EQ(rotA, rotB);
    EXPECT_EQ(energyA, energyB);
  }
}

TEST_F(GpuLocalStepTest, SrArapDeformationsMatchTheCpu) {
  ARAP_REQUIRE_SHARED();
  for (const auto& file : scenarioFiles()) {
    const auto spokes = load(file, EnergyType::Spokes);
    const ArapModel model =
        arap::buildModel(spokes.model.rest, spokes.scenario.weights, EnergyType::SrArap);
    auto cpu = arap::makeCpuLocalStep(model);
    auto gpu = makeStep(model);
    ASSERT_TRUE(gpu);
    // Plain iterations: an accelerated step taken on one side and refused on the other (their
    // energies differ in float) would part the two histories; this compares the local steps.
    arap::DeformerOptions plain;
    plain.acceleration = arap::Acceleration::None;
    arap::Deformer onCpu(model, *cpu, plain), onGpu(model, *gpu, plain);
    ASSERT_TRUE(onCpu.setConstraints(spokes.scenario.constraints).ok());
    onGpu.setSystem(onCpu.system(), spokes.scenario.constraints);
    const int iterations = std::min(spokes.scenario.iterations, 50);
    auto statsCpu = onCpu.run(iterations, 0);
    auto statsGpu = onGpu.run(iterations, 0);
    const double rms = relativeRms(onGpu.positions(), onCpu.positions());
    EXPECT_LT(rms, 1e-4) << spokes.name;
    EXPECT_NEAR(statsGpu.back().energy, statsCpu.back().energy, 1e-4 * statsCpu.back().energy)
        << spokes.name;
    std::printf("%s sr_arap: %d iterations, RMS/diagonal %.2e, energy cpu %.10g gpu %.10g\n",
                spokes.name.c_str(), iterations, rms, statsCpu.back().energy,
                statsGpu.back().energy);
  }
}

// ---------------------------------------------------------------------------------------------
// The device mesh it borrows, and the rest of the interface.

TEST_F(GpuLocalStepTest, ReadsABorrowedDeviceMeshAndNeverWritesItsPositions) {
  auto model = arap::buildModel(grid(6, 1.0, 0.05, false), WeightType::CotanClamped,
                                EnergyType::SpokesAndRims);
  engine::gpu::DeviceMesh mesh(context(), model.rest, model.topology);
  auto borrowing = engine::GpuLocalStep::create(context(), model, &mesh);
  ASSERT_TRUE(borrowing.ok()) << borrowing.error().message;
  auto owning = makeStep(model);
  ASSERT_TRUE(owning);
  const Positions pose = twisted(model.rest.positions);
  mesh.publish(model.rest.positions);
  Positions rhsA, rhsB;
  double energyA = 0, energyB = 0;
  borrowing.value()->fit(pose, {&rhsA, nullptr, &energyA});
  owning->fit(pose, {&rhsB, nullptr, &energyB});
  EXPECT_EQ(rhsA, rhsB);
  EXPECT_EQ(energyA, energyB);
  // The fit works on its own copy of the positions: the published ones stay.
  std::vector<float> drawn(3 * model.rest.vertexCount());
  mesh.positions().download(context(), drawn.data(), drawn.size() * 4);
  for (std::size_t i = 0; i < model.rest.vertexCount(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(drawn[3 * i + c], float(model.rest.positions(i, c)));
}

TEST_F(GpuLocalStepTest, ReportsTimingsAndOnlyWhatIsAsked) {
  auto model =
      arap::buildModel(grid(20, 1.0, 0.01, false), WeightType::CotanClamped, EnergyType::Spokes);
  auto step = makeStep(model);
  ASSERT_TRUE(step);
  EXPECT_EQ(step->name().rfind("gpu (", 0), 0u);
  Positions rhs;
  double energy = -1;
  step->fit(model.rest.positions, {&rhs, nullptr, &energy});
  EXPECT_EQ(rhs.rows(), model.rest.positions.rows());
  EXPECT_NEAR(energy, 0.0, 1e-9);
  const auto& t = step->lastTimings();
  EXPECT_GT(t.totalMs, 0.0);
  EXPECT_EQ(t.gpuMs, 0.0);  // GPU times only when asked for
  EXPECT_EQ(t.rotationsMs, 0.0);
  // With phase timings, the same fit again: the phases fill in and stay within the whole.
  step->setPhaseTimings(true);
  Positions timedRhs;
  step->fit(model.rest.positions, {&timedRhs, nullptr, &energy});
  EXPECT_GT(t.gpuMs, 0.0);
  EXPECT_GT(t.rotationsMs + t.rhsMs, 0.0);
  EXPECT_LE(t.rotationsMs + t.rhsMs, t.gpuMs + 1e-3);
  EXPECT_LE(t.gpuMs, t.totalMs + 1e-3);
  EXPECT_LT((timedRhs - rhs).cwiseAbs().maxCoeff(), 1e-5);
  step->setPhaseTimings(false);
  // Energy alone, as arap::arapEnergy asks.
  double only = -1;
  step->fit(twisted(model.rest.positions), {nullptr, nullptr, &only});
  EXPECT_GT(only, 0.0);
}

TEST(MakeGpuLocalStep, OwnsAValidatedContext) {
  auto model = arap::buildModel(grid(3, 1.0, 0.0, false), WeightType::Uniform, EnergyType::Spokes);
  auto step = engine::makeGpuLocalStep(model, {.deviceName = "", .validation = true});
  if (!step.ok()) GTEST_SKIP() << step.error().message;
  auto* gpu = dynamic_cast<engine::GpuLocalStep*>(step.value().get());
  ASSERT_NE(gpu, nullptr);
  Positions rhs;
  gpu->fit(model.rest.positions, {&rhs});
  EXPECT_EQ(gpu->context().validationMessages(), 0u);
}

TEST(MakeGpuLocalStep, AnUnknownDeviceIsAnError) {
  auto model = arap::buildModel(grid(2, 1.0, 0.0, false), WeightType::Uniform, EnergyType::Spokes);
  auto step = engine::makeGpuLocalStep(model, {.deviceName = "no-such-device-xyz"});
  ASSERT_FALSE(step.ok());
  EXPECT_NE(step.error().message.find("no Vulkan device found"), std::string::npos);
}

}  // namespace

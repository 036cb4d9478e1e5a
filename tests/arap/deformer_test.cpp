// Properties of the deformation: rigid motions are reproduced, the energy never rises, the
// constraints are met exactly, and converged results match established libraries.
#include "arap/deformer.hpp"

#include <cmath>
#include <filesystem>

#include <random>
#include <span>

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

using arap::EnergyType;
using arap::WeightType;

struct Loaded {
  arap::Scenario scenario;
  arap::Mesh mesh;
};

Loaded loadShared(const std::string& name) {
  auto path = test::sharedDir() / "scenarios" / (name + ".json");
  auto scenario = arap::loadScenario(path);
  EXPECT_TRUE(scenario.ok()) << (scenario.ok() ? "" : scenario.error().message);
  auto meshPath = arap::resolveMeshPath(*scenario, path, {});
  EXPECT_TRUE(meshPath.ok());
  auto mesh = arap::readMesh(*meshPath);
  EXPECT_TRUE(mesh.ok()) << (mesh.ok() ? "" : mesh.error().message);
  return {std::move(*scenario), std::move(*mesh)};
}

std::vector<std::string> sharedScenarios() {
  std::vector<std::string> names;
  if (!test::haveShared()) return names;
  for (const auto& entry : std::filesystem::directory_iterator(test::sharedDir() / "scenarios"))
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  const double rms = std::sqrt((a - b).rowwise().squaredNorm().mean());
  return rms / arap::boundingBoxDiagonal(b);
}

// Every vertex constrained to one rigid motion except a free middle: the free part must follow
// the same motion exactly, with zero energy.
class RigidMotion : public ::testing::TestWithParam<std::tuple<WeightType, EnergyType>> {};

TEST_P(RigidMotion, IsReproducedWithZeroEnergy) {
  const auto [weights, energy] = GetParam();
  arap::Mesh tube = arap::makeTube(24, 12);
  auto bend = arap::makeBendScenario(tube);
  arap::RigidTransform motion;
  motion.translate = {0.3, -0.2, 0.5};
  motion.axis = {1, 2, 3};
  motion.degrees = 70;
  motion.pivot = {0.1, 0.2, -0.1};
  arap::Constraints c;
  arap::HandleGroup all{bend.constraints.fixed, motion};
  for (auto v : bend.constraints.handles[0].vertices) all.vertices.push_back(v);
  c.handles.push_back(all);

  const auto model = arap::buildModel(tube, weights, energy);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local);
  ASSERT_TRUE(d.setConstraints(c).ok());
  // From the rest pose, ARAP converges to the rigid motion (its unique zero of the energy).
  const auto stats = d.run(1000, 0);
  double scale = 0;
  for (double w : model.edgeWeights) scale += std::abs(w);
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v) {
    const Eigen::Vector3d expected = motion.apply(tube.positions.row(v).transpose());
    EXPECT_LT((d.positions().row(v).transpose() - expected).norm(), 1e-9) << "vertex " << v;
  }
  EXPECT_LT(stats.back().energy, 1e-20 * scale);
  EXPECT_LT(arap::arapEnergy(model, d.positions()), 1e-20 * scale);
}

INSTANTIATE_TEST_SUITE_P(
    AllWeights, RigidMotion,
    ::testing::Combine(::testing::Values(WeightType::Cotan, WeightType::CotanClamped,
                                         WeightType::Uniform),
                       ::testing::Values(EnergyType::Spokes, EnergyType::SpokesAndRims)));

// With negative weights (armadillo has 101 negative cotan edges) a rigid pose need not be a
// minimum: the energy can drop below zero. Clamped and uniform weights keep it a fixed point.
TEST(Deformer, RigidPoseIsAFixedPointOnASharedMesh) {
  ARAP_REQUIRE_SHARED();
  auto [scenario, mesh] = loadShared("armadillo_1k_bend");
  arap::Constraints c;
  arap::HandleGroup all{scenario.constraints.fixed, scenario.constraints.handles[0].transform};
  for (auto v : scenario.constraints.handles[0].vertices) all.vertices.push_back(v);
  c.handles.push_back(all);
  for (auto weights : {WeightType::CotanClamped, WeightType::Uniform})
    for (auto energy : {EnergyType::Spokes, EnergyType::SpokesAndRims}) {
      const auto model = arap::buildModel(mesh, weights, energy);
      auto local = arap::makeCpuLocalStep(model);
      arap::Deformer d(model, *local);
      ASSERT_TRUE(d.setConstraints(c).ok());
      arap::Positions expected(mesh.positions.rows(), 3);
      for (Eigen::Index v = 0; v < expected.rows(); ++v)
        expected.row(v) = all.transform.apply(mesh.positions.row(v).transpose()).transpose();
      // The rigid pose is a fixed point of the iteration, even with negative cotangent weights.
      d.setPositions(expected);
      const auto stats = d.run(3, 0);
      EXPECT_LT(rmsOverDiagonal(d.positions(), expected), 1e-12);
      EXPECT_LT(stats.back().energy, 1e-24);
    }
}

class SharedScenario : public ::testing::TestWithParam<std::string> {};

TEST_P(SharedScenario, EnergyNeverRisesAndConstraintsHold) {
  ARAP_REQUIRE_SHARED();
  auto [scenario, mesh] = loadShared(GetParam());
  const auto model = arap::buildModel(mesh, scenario.weights, scenario.energy);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local);
  ASSERT_TRUE(d.setConstraints(scenario.constraints).ok());
  double previous = d.energy();
  const auto stats = d.run(std::min(scenario.iterations, 200), 0);
  for (std::size_t k = 0; k < stats.size(); ++k) {
    EXPECT_LE(stats[k].energy, previous * (1 + 1e-12) + 1e-300) << "iteration " << k + 1;
    previous = stats[k].energy;
  }
  arap::Positions targets = mesh.positions;
  scenario.constraints.applyTargets(mesh.positions, targets);
  for (auto v : scenario.constraints.fixed)
    EXPECT_EQ(d.positions().row(v), mesh.positions.row(v)) << "fixed vertex " << v;
  for (const auto& h : scenario.constraints.handles)
    for (auto v : h.vertices)
      EXPECT_EQ(d.positions().row(v), targets.row(v)) << "handle vertex " << v;
}

INSTANTIATE_TEST_SUITE_P(All, SharedScenario, ::testing::ValuesIn(sharedScenarios()));
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SharedScenario);

class Reference : public ::testing::TestWithParam<std::string> {};

TEST_P(Reference, ConvergedResultMatches) {
  ARAP_REQUIRE_SHARED();
  auto [scenario, mesh] = loadShared(GetParam());
  auto reference = arap::readMesh(test::sharedDir() / "reference" / (GetParam() + "_1000.obj"));
  ASSERT_TRUE(reference.ok());
  const auto model = arap::buildModel(mesh, scenario.weights, scenario.energy);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local);
  ASSERT_TRUE(d.setConstraints(scenario.constraints).ok());
  d.run(1000, 1e-13);
  const double referenceEnergy = arap::arapEnergy(model, reference->positions);
  EXPECT_LT(rmsOverDiagonal(d.positions(), reference->positions), 1e-4);
  EXPECT_NEAR(d.energy(), referenceEnergy, 1e-5 * std::abs(referenceEnergy));
}

INSTANTIATE_TEST_SUITE_P(Converged, Reference,
                         ::testing::Values("square_21_bend", "bar1_bend", "cactus_highres_bend"));

TEST(System, RefusesAComponentWithoutConstraints) {
  arap::Mesh a = arap::makeTube(4, 5), b = arap::makeTube(4, 5);
  arap::Mesh both;
  both.positions.resize(a.positions.rows() * 2, 3);
  both.positions << a.positions, (b.positions.rowwise() + Eigen::RowVector3d(0, 3, 0));
  both.triangles.resize(a.triangles.rows() * 2, 3);
  both.triangles << a.triangles,
      (b.triangles.array() + static_cast<std::uint32_t>(a.positions.rows())).matrix();
  const auto model = arap::buildModel(both, WeightType::Cotan, EnergyType::Spokes);
  std::vector<std::uint8_t> mask(both.vertexCount(), 0);
  mask[0] = 1;
  auto system = arap::System::build(model, mask);
  ASSERT_FALSE(system.ok());
  EXPECT_NE(system.error().message.find("connected component 1 ("), std::string::npos);
  EXPECT_NE(system.error().message.find(std::to_string(a.positions.rows()) + " vertices"),
            std::string::npos)
      << system.error().message;
  mask[a.positions.rows()] = 1;
  EXPECT_TRUE(arap::System::build(model, mask).ok());
}

TEST(System, RefusesWhenNothingIsFree) {
  const auto model =
      arap::buildModel(arap::makeTube(4, 5), WeightType::Uniform, EnergyType::Spokes);
  std::vector<std::uint8_t> mask(model.rest.vertexCount(), 1);
  auto system = arap::System::build(model, mask);
  ASSERT_FALSE(system.ok());
  EXPECT_NE(system.error().message.find("no free vertex"), std::string::npos);
}

TEST(System, EverySolverGivesTheSameResult) {
  const auto tube = arap::makeTube(16, 8);
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::Cotan, EnergyType::Spokes);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer reference(model, *local);
  ASSERT_TRUE(reference.setConstraints(bend.constraints, arap::SolverKind::Eigen).ok());
  EXPECT_EQ(reference.system()->solverName(), "eigen-simplicial-ldlt");
  reference.run(10, 0);
  for (auto kind :
       {arap::SolverKind::Auto, arap::SolverKind::Cholmod, arap::SolverKind::CholmodSimplicial}) {
    arap::Deformer d(model, *local);
    auto set = d.setConstraints(bend.constraints, kind);
    if (!set.ok()) {
      EXPECT_NE(set.error().message.find("no CHOLMOD"), std::string::npos);
      continue;
    }
    d.run(10, 0);
    EXPECT_LT(rmsOverDiagonal(d.positions(), reference.positions()), 1e-10)
        << d.system()->solverName();
  }
}

// multiply() reads L_ff from the rows it lays out of both triangles, on the pool, form() from
// the lower triangle alone: bᵀ (L_ff a) must equal form(b, a) and form(a, b), and L_ff times a
// solve of b must give b back. The 50k-vertex tube spans many row chunks.
TEST(System, MultiplyAgreesWithTheFormAndUndoesTheSolve) {
  for (int rings : {8, 420}) {
    const auto tube = arap::makeTube(rings, rings == 8 ? 6 : 120);
    const auto bend = arap::makeBendScenario(tube);
    const auto model = arap::buildModel(tube, WeightType::Cotan, EnergyType::Spokes);
    auto system = arap::System::build(model, bend.constraints.constrainedMask(tube.vertexCount()));
    ASSERT_TRUE(system.ok());
    const auto n = static_cast<Eigen::Index>((*system)->freeCount());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uniform(-1, 1);
    arap::FreeVectors a(n, 3), b(n, 3), la, x, lx;
    for (Eigen::Index k = 0; k < a.size(); ++k) {
      a.data()[k] = uniform(rng);
      b.data()[k] = uniform(rng);
    }
    (*system)->multiply(a, la);
    const double dot = (b.array() * la.array()).sum();
    const double scale = b.norm() * la.norm();
    EXPECT_NEAR(dot, (*system)->form(b, a), 1e-12 * scale) << rings;
    EXPECT_NEAR(dot, (*system)->form(a, b), 1e-12 * scale) << rings;
    (*system)->solve(b, x);
    (*system)->multiply(x, lx);
    EXPECT_LT((lx - b).norm(), 1e-8 * b.norm()) << rings;
  }
}

// From 40k free vertices a CHOLMOD solve runs in two lanes (x and y on the caller, z on a
// worker, each with its own workspaces): it must give what one lane and Eigen give.
TEST(System, TwoLaneSolveOfALargeSystemMatchesEigen) {
  const auto tube = arap::makeTube(420, 120);  // 50,400 vertices
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  const auto mask = bend.constraints.constrainedMask(model.rest.vertexCount());
  auto eigen = arap::System::build(model, mask, arap::SolverKind::Eigen);
  // Whole-mesh AMD: the Auto ordering of a mesh this large cuts it in halves (tested below).
  auto cholmod = arap::System::build(model, mask, arap::SolverKind::Auto,
                                     arap::computeOrdering(model, arap::OrderingMethod::Amd));
  ASSERT_TRUE(eigen.ok() && cholmod.ok());
  if ((*cholmod)->solverName() == "eigen-simplicial-ldlt") GTEST_SKIP() << "no CHOLMOD";
  ASSERT_EQ((*cholmod)->solverName(), "cholmod-supernodal");
  ASSERT_GE((*cholmod)->freeCount(), 40000u);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-1, 1);
  arap::FreeVectors b(static_cast<Eigen::Index>((*cholmod)->freeCount()), 3);
  for (Eigen::Index k = 0; k < b.size(); ++k) b.data()[k] = uniform(rng);
  arap::FreeVectors expected, x, again;
  (*eigen)->solve(b, expected);
  (*cholmod)->solve(b, x);
  (*cholmod)->solve(b, again);  // the lanes' workspaces are reused
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT((x.col(c) - expected.col(c)).norm(), 1e-10 * expected.col(c).norm())
        << "column " << c;
    EXPECT_EQ(x.col(c), again.col(c)) << "column " << c;
  }
}

std::uint64_t total(const arap::SparsityImage& image) {
  std::uint64_t sum = 0;
  for (auto c : image.counts) sum += c;
  return sum;
}

// The solution of L_ff x = b for random b, by `system` and by Eigen's LDLᵀ, as the largest
// relative difference over the three columns; solving twice must give the same bits.
double differenceFromEigen(const arap::ArapModel& model, std::span<const std::uint8_t> mask,
                           const arap::System& system) {
  auto eigen = arap::System::build(model, mask, arap::SolverKind::Eigen);
  EXPECT_TRUE(eigen.ok());
  if (!eigen.ok()) return 1;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(-1, 1);
  arap::FreeVectors b(static_cast<Eigen::Index>(system.freeCount()), 3);
  for (Eigen::Index k = 0; k < b.size(); ++k) b.data()[k] = uniform(rng);
  arap::FreeVectors expected, x, again;
  (*eigen)->solve(b, expected);
  system.solve(b, x);
  system.solve(b, again);  // workspaces are reused
  EXPECT_EQ(x, again);
  double worst = 0;
  for (int c = 0; c < 3; ++c)
    worst = std::max(worst, (x.col(c) - expected.col(c)).norm() / expected.col(c).norm());
  return worst;
}

// The thread budget of the halves (the machine's cores would cut more finely on a larger
// machine; tests/arap/partition_test.cpp covers other counts).
const arap::SolverOptions kTwoThreads{.threads = 2};

// A Halves ordering cuts the mesh in two: the halves are factored on two threads and joined
// through the separator's dense Schur complement. Same solution as Eigen's, a factor pattern
// that counts every non-zero, and whole-matrix factoring where the cut leaves one half with
// too few free vertices.
TEST(System, HalvesFactorizationMatchesEigen) {
  const auto tube = arap::makeTube(64, 24);
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  const auto ordering = arap::computeOrdering(model, arap::OrderingMethod::Halves, kTwoThreads);
  if (ordering->method == "none") GTEST_SKIP() << "no CHOLMOD";
  ASSERT_EQ(ordering->method, "halves+amd");
  ASSERT_EQ(ordering->part.size(), tube.vertexCount());
  std::array<std::size_t, 3> sizes{};
  for (const auto p : ordering->part) ++sizes.at(p);
  EXPECT_GT(sizes[0], tube.vertexCount() / 3);
  EXPECT_GT(sizes[1], tube.vertexCount() / 3);
  EXPECT_LE(sizes[2], 2u * 24);  // a ring or two of the tube
  // No edge joins the halves.
  for (std::uint32_t v = 0; v < tube.vertexCount(); ++v)
    for (std::uint32_t e = model.topology.offsets[v]; e < model.topology.offsets[v + 1]; ++e)
      EXPECT_EQ(ordering->part[v] + ordering->part[model.topology.neighbors[e]] == 1, false);

  const auto mask = bend.constraints.constrainedMask(tube.vertexCount());
  for (auto kind : {arap::SolverKind::Auto, arap::SolverKind::Cholmod}) {
    auto system = arap::System::build(model, mask, kind, ordering, kTwoThreads);
    ASSERT_TRUE(system.ok()) << system.error().message;
    EXPECT_NE((*system)->solverName().find("-halves"), std::string::npos);
    EXPECT_LT(differenceFromEigen(model, mask, **system), 1e-10) << (*system)->solverName();
    EXPECT_EQ(total((*system)->factorPattern()), (*system)->factorNonZeros());
  }

  // Fix all of half 1 but a few vertices: too few free there to be worth a thread.
  auto lopsided = mask;
  std::size_t keptFree = 0;
  for (std::uint32_t v = 0; v < tube.vertexCount(); ++v)
    if (ordering->part[v] == 1 && !lopsided[v] && ++keptFree > 20) lopsided[v] = 1;
  auto whole = arap::System::build(model, lopsided, arap::SolverKind::Auto, ordering, kTwoThreads);
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  EXPECT_EQ((*whole)->solverName().find("-halves"), std::string::npos);
  EXPECT_LT(differenceFromEigen(model, lopsided, **whole), 1e-10);
}

// A second component that lies wholly in one half never reaches the separator, so its part of
// the elimination tree is apart from the separator's; whichever way the system is factored, it
// must solve as Eigen does.
TEST(System, HalvesWithAComponentAwayFromTheSeparator) {
  auto mesh = arap::makeTube(64, 24);
  const auto small = arap::makeTube(8, 8);
  const auto offset = static_cast<std::uint32_t>(mesh.vertexCount());
  arap::Mesh both;
  both.positions.resize(mesh.positions.rows() + small.positions.rows(), 3);
  both.positions << mesh.positions, small.positions;
  for (Eigen::Index v = offset; v < both.positions.rows(); ++v) {
    both.positions(v, 0) = -0.8 + 0.1 * both.positions(v, 0);  // x in [-0.9, -0.7]: half 0
    both.positions(v, 1) += 1.0;                               // beside the big tube
  }
  both.triangles.resize(mesh.triangles.rows() + small.triangles.rows(), 3);
  both.triangles << mesh.triangles, (small.triangles.array() + offset).matrix();
  auto bend = arap::makeBendScenario(mesh);
  bend.constraints.fixed.push_back(offset);  // anchors the small tube
  const auto model = arap::buildModel(both, WeightType::CotanClamped, EnergyType::Spokes);
  const auto ordering = arap::computeOrdering(model, arap::OrderingMethod::Halves, kTwoThreads);
  if (ordering->method == "none") GTEST_SKIP() << "no CHOLMOD";
  for (std::uint32_t v = offset; v < both.vertexCount(); ++v) EXPECT_EQ(ordering->part[v], 0);
  const auto mask = bend.constraints.constrainedMask(both.vertexCount());
  auto system = arap::System::build(model, mask, arap::SolverKind::Auto, ordering, kTwoThreads);
  ASSERT_TRUE(system.ok()) << system.error().message;
  EXPECT_LT(differenceFromEigen(model, mask, **system), 1e-10) << (*system)->solverName();
}

// Weights that make L_ff indefinite (here all negated: negative definite) are refused with a
// message naming the problem by every solver, a factor in halves included.
TEST(System, RefusesAnIndefiniteMatrix) {
  const auto tube = arap::makeTube(64, 24);
  const auto bend = arap::makeBendScenario(tube);
  auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  for (double& w : model.edgeWeights) w = -w;
  const auto mask = bend.constraints.constrainedMask(tube.vertexCount());
  const auto halves = arap::computeOrdering(model, arap::OrderingMethod::Halves, kTwoThreads);
  for (const auto kind :
       {arap::SolverKind::Eigen, arap::SolverKind::Auto, arap::SolverKind::Cholmod})
    for (const auto& ordering : {std::shared_ptr<const arap::Ordering>{}, halves}) {
      auto system = arap::System::build(model, mask, kind, ordering, kTwoThreads);
      ASSERT_FALSE(system.ok()) << (*system)->solverName();
      if (system.error().message.find("no CHOLMOD") != std::string::npos) continue;
      EXPECT_NE(system.error().message.find("not positive definite"), std::string::npos)
          << system.error().message;
    }
}

// From 40k vertices the Auto ordering cuts the mesh, in halves with a budget of two threads.
TEST(System, LargeMeshIsFactoredInHalvesByDefault) {
  const auto tube = arap::makeTube(420, 120);  // 50,400 vertices
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  const auto mask = bend.constraints.constrainedMask(model.rest.vertexCount());
  auto system = arap::System::build(model, mask, arap::SolverKind::Auto, {}, kTwoThreads);
  ASSERT_TRUE(system.ok()) << system.error().message;
  if ((*system)->solverName() == "eigen-simplicial-ldlt") GTEST_SKIP() << "no CHOLMOD";
  EXPECT_EQ((*system)->orderingName(), "halves+amd");
  // 20k free per half: supernodal from SolverOptions::leafSupernodalFrom (10k).
  EXPECT_EQ((*system)->solverName(), "cholmod-supernodal-halves");
  EXPECT_LT(differenceFromEigen(model, mask, **system), 1e-10);
}

TEST(Deformer, MovingTargetsDoesNotRefactor) {
  const auto tube = arap::makeTube(16, 8);
  auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local);
  ASSERT_TRUE(d.setConstraints(bend.constraints).ok());
  const auto* before = d.system().get();
  bend.constraints.handles[0].transform.degrees = 10;
  d.setTargets(bend.constraints);
  EXPECT_EQ(d.system().get(), before);
  d.run(3, 0);
  const auto v = bend.constraints.handles[0].vertices[0];
  EXPECT_EQ(d.positions().row(v).transpose(),
            bend.constraints.handles[0].transform.apply(tube.positions.row(v).transpose()));
}

TEST(Deformer, ToleranceStopsEarlyAndZeroRunsEveryIteration) {
  const auto tube = arap::makeTube(16, 8);
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local);
  ASSERT_TRUE(d.setConstraints(bend.constraints).ok());
  const auto stats = d.run(1000, 1e-3);
  EXPECT_LT(stats.size(), 1000u);
  EXPECT_TRUE(d.converged());
  d.resetPose();
  EXPECT_FALSE(d.converged());
  EXPECT_EQ(d.run(37, 0).size(), 37u);
  EXPECT_FALSE(d.converged());
}

}  // namespace

namespace {

// The patterns shown by the editor count every non-zero of L_ff (lower triangle) and of L.
TEST(System, SparsityPatternsCountEveryNonZero) {
  const auto tube = arap::makeTube(16, 8);
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::Uniform, EnergyType::Spokes);
  const auto mask = bend.constraints.constrainedMask(tube.vertexCount());
  for (auto kind :
       {arap::SolverKind::Eigen, arap::SolverKind::Cholmod, arap::SolverKind::CholmodSimplicial}) {
    auto system = arap::System::build(model, mask, kind);
    if (!system.ok()) continue;  // a build without CHOLMOD
    const auto& matrix = (*system)->matrixPattern();
    const auto& factor = (*system)->factorPattern();
    ASSERT_EQ(matrix.counts.size(), std::size_t(matrix.size) * matrix.size);
    EXPECT_EQ(total(matrix), (*system)->matrixNonZeros()) << (*system)->solverName();
    EXPECT_GE(total(factor), (*system)->matrixNonZeros()) << (*system)->solverName();  // fill-in
    // Lower triangular: nothing above the diagonal cells.
    for (int r = 0; r < matrix.size; ++r)
      for (int c = r + 1; c < matrix.size; ++c) EXPECT_EQ(matrix.counts[r * matrix.size + c], 0u);
  }
}

}  // namespace

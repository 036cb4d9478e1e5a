// The multiresolution start: the hierarchy's levels shrink and index their finer level
// correctly, constraints reach every level, and a solve started from the coarse levels' pose
// ends at the fine mesh's own fixed point (the pose plain iterations from rest converge to).
#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/deformer.hpp"
#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/multires.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

using arap::WeightType;

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b);
}

// A tube without its caps: two boundary loops, and the two cap centres left unreferenced.
arap::Mesh openTube(int segments, int sides) {
  arap::Mesh m = arap::makeTube(segments, sides);
  m.triangles.conservativeResize(m.triangles.rows() - 2 * sides, 3);
  return m;
}

// Two tubes side by side: two components.
arap::Mesh twoTubes(int segments, int sides) {
  const arap::Mesh a = arap::makeTube(segments, sides);
  arap::Mesh m;
  const auto n = a.positions.rows();
  m.positions.resize(2 * n, 3);
  m.positions.topRows(n) = a.positions;
  m.positions.bottomRows(n) = a.positions;
  m.positions.bottomRows(n).col(1).array() += 1.0;
  m.triangles.resize(2 * a.triangles.rows(), 3);
  m.triangles.topRows(a.triangles.rows()) = a.triangles;
  m.triangles.bottomRows(a.triangles.rows()) = a.triangles.array() + static_cast<std::uint32_t>(n);
  return m;
}

constexpr arap::HierarchyOptions kSmall{.ratio = 4.0, .coarsest = 300};

struct Result {
  arap::Positions positions;
  int iterations = 0;
  bool converged = false;
  double energy = 0;
};

Result converge(const arap::ArapModel& model, const arap::Constraints& constraints,
                const arap::Positions* start, arap::DeformerOptions options = {},
                int limit = 20000) {
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local, options);
  auto ok = d.setConstraints(constraints);
  EXPECT_TRUE(ok.ok()) << (ok.ok() ? "" : ok.error().message);
  if (start) d.setPositions(*start);
  Result r;
  r.iterations = static_cast<int>(d.run(limit).size());
  r.converged = d.converged();
  r.positions = d.positions();
  r.energy = d.energy();
  return r;
}

arap::Positions multiresPose(const std::shared_ptr<const arap::Hierarchy>& h,
                             const arap::Constraints& constraints,
                             std::vector<arap::MultiresLevelStats>* stats = nullptr) {
  arap::MultiresStart start(h, constraints);
  EXPECT_EQ(start.note(), "");
  EXPECT_EQ(start.levels() + 1, h->levelCount());
  return start.solve(stats);
}

TEST(Multires, LevelsShrinkAndIndexTheirFinerLevel) {
  const arap::ArapModel model =
      arap::buildModel(arap::makeTube(100, 40), WeightType::Cotan, arap::EnergyType::Spokes);
  const auto h = arap::Hierarchy::build(model, kSmall);
  ASSERT_GE(h->levelCount(), 3u);
  for (std::size_t k = 1; k < h->levelCount(); ++k) {
    const auto& level = h->level(k);
    const auto& finer = h->model(k - 1);
    const std::size_t n = level.model.rest.vertexCount();
    SCOPED_TRACE(k);
    EXPECT_LT(2 * n, finer.rest.vertexCount());  // a few times coarser
    EXPECT_GE(n, 300u / 2);
    EXPECT_EQ(level.model.weightType, WeightType::CotanClamped);  // never negative weights
    ASSERT_EQ(level.finer.size(), n);
    ASSERT_EQ(level.finest.size(), n);
    ASSERT_EQ(level.parent.size(), finer.rest.vertexCount());
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_LT(level.finer[i], finer.rest.vertexCount());
      if (i > 0) {
        EXPECT_LT(level.finer[i - 1], level.finer[i]);
      }
      // A subset: the same rest position as the fine vertex it came from.
      EXPECT_EQ(level.model.rest.positions.row(i), model.rest.positions.row(level.finest[i]));
      EXPECT_EQ(level.parent[level.finer[i]], i);  // a kept vertex is its own parent
    }
    for (std::uint32_t p : level.parent) EXPECT_LT(p, n);  // one component, all reachable
    for (Eigen::Index f = 0; f < level.model.rest.triangles.rows(); ++f)
      for (int c = 0; c < 3; ++c) EXPECT_LT(level.model.rest.triangles(f, c), n);
  }
}

TEST(Multires, SmallMeshHasOneLevel) {
  const arap::ArapModel model =
      arap::buildModel(arap::makeTube(8, 6), WeightType::Cotan, arap::EnergyType::Spokes);
  const auto h = arap::Hierarchy::build(model);
  EXPECT_EQ(h->levelCount(), 1u);
  arap::Scenario s = arap::makeBendScenario(model.rest);
  arap::MultiresStart start(h, s.constraints);
  EXPECT_EQ(start.levels(), 0u);
  arap::Positions expected = model.rest.positions;
  s.constraints.applyTargets(model.rest.positions, expected);
  EXPECT_EQ(start.solve(), expected);
}

TEST(Multires, EveryConstrainedVertexIsHeldOnEveryLevel) {
  const arap::ArapModel model =
      arap::buildModel(arap::makeTube(100, 40), WeightType::Cotan, arap::EnergyType::Spokes);
  const auto h = arap::Hierarchy::build(model, kSmall);
  arap::Scenario s = arap::makeBendScenario(model.rest);
  // A handle of one vertex in the middle of the tube, which the simplifier may well remove.
  arap::HandleGroup single;
  single.vertices = {static_cast<std::uint32_t>(50 * 40 + 7)};
  single.transform.translate = Eigen::Vector3d(0, 0.05, 0);
  s.constraints.handles.push_back(single);
  for (std::size_t k = 1; k < h->levelCount(); ++k) {
    SCOPED_TRACE(k);
    const arap::Constraints c = arap::constraintsOnLevel(*h, k, s.constraints);
    ASSERT_TRUE(c.validate(h->model(k).rest.vertexCount()).ok());
    ASSERT_EQ(c.handles.size(), 2u);
    ASSERT_EQ(c.handles[1].vertices.size(), 1u);  // the single handle is held by one vertex
    std::set<std::uint32_t> fixed(c.fixed.begin(), c.fixed.end());
    std::set<std::uint32_t> moved(c.handles[0].vertices.begin(), c.handles[0].vertices.end());
    // A kept vertex keeps its own group.
    std::set<std::uint32_t> fineFixed(s.constraints.fixed.begin(), s.constraints.fixed.end());
    for (std::uint32_t i = 0; i < h->level(k).finest.size(); ++i)
      if (fineFixed.count(h->level(k).finest[i])) {
        EXPECT_TRUE(fixed.count(i)) << i;
      }
    // Every constrained fine vertex's ancestor on this level is constrained.
    for (std::uint32_t v : s.constraints.fixed) {
      std::uint32_t a = v;
      for (std::size_t j = 1; j <= k; ++j) a = h->level(j).parent[a];
      EXPECT_TRUE(fixed.count(a) || moved.count(a) || a == c.handles[1].vertices[0]);
    }
  }
}

TEST(Multires, ProlongationOfARigidMotionIsThatMotion) {
  const arap::ArapModel model =
      arap::buildModel(arap::makeTube(100, 40), WeightType::Cotan, arap::EnergyType::Spokes);
  const auto h = arap::Hierarchy::build(model, kSmall);
  ASSERT_GE(h->levelCount(), 2u);
  const arap::ArapModel& coarse = h->model(1);
  arap::RigidTransform t;
  t.axis = Eigen::Vector3d(1, 2, 3);
  t.degrees = 30;
  t.translate = Eigen::Vector3d(0.1, -0.2, 0.3);
  auto move = [&](const arap::Positions& rest) {
    arap::Positions out = rest;
    for (Eigen::Index i = 0; i < rest.rows(); ++i)
      out.row(i) = t.apply(rest.row(i).transpose()).transpose();
    return out;
  };
  const arap::Positions x = move(coarse.rest.positions);
  auto local = arap::makeCpuLocalStep(coarse);
  arap::Positions rhs;
  arap::Rotations rotations;
  local->fit(x, {.rhs = &rhs, .rotations = &rotations});
  const arap::Positions fine = arap::prolongate(*h, 1, x, rotations);
  EXPECT_LT(rmsOverDiagonal(fine, move(model.rest.positions)), 1e-12);
}

// The multiresolution start leads to the fine mesh's converged pose: the one plain-from-rest
// iterations converge to, at an energy no higher than 1000 plain iterations reach, and a fixed
// point of the plain iteration.
void expectSameFixedPoint(const arap::Mesh& mesh, WeightType weights) {
  const arap::ArapModel model = arap::buildModel(mesh, weights, arap::EnergyType::Spokes);
  const arap::Scenario s = arap::makeBendScenario(model.rest);
  const auto h = arap::Hierarchy::build(model, kSmall);
  ASSERT_GE(h->levelCount(), 2u);
  std::vector<arap::MultiresLevelStats> stats;
  const arap::Positions pose = multiresPose(h, s.constraints, &stats);
  ASSERT_EQ(stats.size() + 1, h->levelCount());
  EXPECT_GT(stats.front().level, stats.back().level);  // coarsest first
  EXPECT_TRUE(stats.front().converged);  // the coarsest level; those between are capped

  const Result multires = converge(model, s.constraints, &pose);
  const Result fromRest = converge(model, s.constraints, nullptr);
  ASSERT_TRUE(multires.converged);
  ASSERT_TRUE(fromRest.converged);
  EXPECT_LT(rmsOverDiagonal(multires.positions, fromRest.positions), 1e-6);

  const Result plain = converge(model, s.constraints, nullptr,
                                {.acceleration = arap::Acceleration::None, .tolerance = 0}, 1000);
  EXPECT_LE(multires.energy, plain.energy + 1e-6 * std::abs(plain.energy));

  // One plain iteration from the result hardly moves it.
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local, {.acceleration = arap::Acceleration::None});
  ASSERT_TRUE(d.setConstraints(s.constraints).ok());
  d.setPositions(multires.positions);
  EXPECT_LT(d.iterate().residual, 1e-8);
}

TEST(Multires, ConvergesToTheFineFixedPoint) {
  expectSameFixedPoint(arap::makeTube(100, 32), WeightType::CotanClamped);
}

TEST(Multires, ConvergesToTheFineFixedPointWithCotanWeights) {
  expectSameFixedPoint(arap::makeTube(100, 32), WeightType::Cotan);
}

TEST(Multires, ConvergesToTheFineFixedPointWithBoundaries) {
  expectSameFixedPoint(openTube(100, 32), WeightType::CotanClamped);
}

TEST(Multires, ConvergesToTheFineFixedPointOnTwoComponents) {
  expectSameFixedPoint(twoTubes(60, 24), WeightType::CotanClamped);
}

// `arap deform --multires`: forced on a mesh with a coarser level, the report lists each level
// and the result is the one without it; a bad value is bad input. Both runs use a tolerance of
// 1e-10: at the default 1e-8 the stopping rule let this multires run stop 1.1e-6 of the
// diagonal from the fixed point (the run from rest 1.6e-7), its rate estimate fooled by the
// smooth error the start leaves; the rule is not this test's subject.
TEST(Multires, DeformReportsLevelsAndMatchesTheRunWithout) {
  test::TempDir dir;
  const arap::Mesh tube = arap::makeTube(160, 40);  // 6442 vertices: one coarser level
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", tube).ok());
  arap::Scenario s = arap::makeBendScenario(tube);
  s.mesh = "tube.obj";
  s.weights = WeightType::CotanClamped;
  test::writeText(dir / "tube.json", arap::toJson(s));
  auto q = [](const std::filesystem::path& p) { return "'" + p.string() + "'"; };
  const std::string scenario = q(dir / "tube.json");

  auto on =
      test::runCli("deform " + scenario + " --backend cpu --tolerance 1e-10 --multires on -o " +
                   q(dir / "on.obj") + " --report " + q(dir / "on.json"));
  ASSERT_EQ(on.status, 0) << on.err;
  EXPECT_NE(on.err.find("multires: on: 6442 vertices, 1 coarse level"), std::string::npos)
      << on.err;
  auto report = nlohmann::json::parse(test::readText(dir / "on.json"));
  ASSERT_TRUE(report["multires"]["used"].get<bool>());
  const auto& levels = report["multires"]["levels"];
  ASSERT_EQ(levels.size(), 2u);
  EXPECT_EQ(levels[1]["level"], 0);
  EXPECT_EQ(levels[1]["vertices"], 6442);
  EXPECT_EQ(levels[1]["iterations"], report["iterations"].size());
  EXPECT_LT(levels[0]["vertices"].get<int>(), 3500);
  EXPECT_TRUE(report["converged"].get<bool>());

  auto off =
      test::runCli("deform " + scenario + " --backend cpu --tolerance 1e-10 --multires off -o " +
                   q(dir / "off.obj") + " --report " + q(dir / "off.json"));
  ASSERT_EQ(off.status, 0) << off.err;
  EXPECT_FALSE(nlohmann::json::parse(test::readText(dir / "off.json"))["multires"]["used"]);
  auto a = arap::readMesh(dir / "on.obj");
  auto b = arap::readMesh(dir / "off.obj");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT(rmsOverDiagonal(a->positions, b->positions), 1e-6);

  auto bad = test::runCli("deform " + scenario + " --multires sometimes");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--multires must be auto, on or off"), std::string::npos) << bad.err;
}

// auto's decision: by size, and never with L-BFGS, which converges from the rest pose sooner
// and to the fixed point plain iterations head for.
TEST(Multires, AutoDecidesBySizeAndAcceleration) {
  using arap::Acceleration;
  const std::size_t large = arap::kMultiresAutoVertices;
  EXPECT_TRUE(arap::multiresAutoDeclines(large, Acceleration::Anderson).empty());
  EXPECT_TRUE(arap::multiresAutoDeclines(large, Acceleration::None).empty());
  const std::string lbfgs = arap::multiresAutoDeclines(large, Acceleration::Lbfgs);
  EXPECT_NE(lbfgs.find("auto: off with lbfgs"), std::string::npos) << lbfgs;
  const std::string small = arap::multiresAutoDeclines(large - 1, Acceleration::Anderson);
  EXPECT_NE(small.find("below " + std::to_string(large)), std::string::npos) << small;
}

}  // namespace

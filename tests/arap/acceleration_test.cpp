// Anderson acceleration and the stopping rule: the energy never rises, accelerated and plain
// iterations converge to the same pose (and to the established libraries' results), and a run
// that says it converged is as close to the solution as its tolerance claims.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "arap/convergence.hpp"
#include "arap/deformer.hpp"
#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

using arap::Acceleration;
using arap::EnergyType;
using arap::WeightType;

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b);
}

struct Problem {
  arap::Scenario scenario;
  arap::Mesh mesh;
};

Problem loadShared(const std::filesystem::path& path) {
  auto scenario = arap::loadScenario(path);
  EXPECT_TRUE(scenario.ok()) << (scenario.ok() ? "" : scenario.error().message);
  auto meshPath = arap::resolveMeshPath(*scenario, path, test::sharedDir());
  EXPECT_TRUE(meshPath.ok());
  auto mesh = arap::readMesh(*meshPath);
  EXPECT_TRUE(mesh.ok());
  return {std::move(*scenario), std::move(*mesh)};
}

Problem tubeBend() {
  Problem p;
  p.mesh = arap::makeTube(32, 12);
  p.scenario = arap::makeBendScenario(p.mesh);
  p.scenario.weights = WeightType::CotanClamped;
  return p;
}

struct Solved {
  arap::Positions positions;
  std::vector<arap::IterationStats> stats;
  bool converged = false;
};

Solved solve(const arap::ArapModel& model, const arap::Constraints& constraints,
             arap::DeformerOptions options, int maxIterations = 20000) {
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer d(model, *local, options);
  EXPECT_TRUE(d.setConstraints(constraints).ok());
  Solved s;
  s.stats = d.run(maxIterations);
  s.positions = d.positions();
  s.converged = d.converged();
  return s;
}

TEST(Anderson, EnergyNeverRisesAndMostIteratesAreAccelerated) {
  const Problem p = tubeBend();
  for (auto energy : {EnergyType::Spokes, EnergyType::SpokesAndRims}) {
    const auto model = arap::buildModel(p.mesh, p.scenario.weights, energy);
    const Solved s = solve(model, p.scenario.constraints,
                           {.acceleration = Acceleration::Anderson, .tolerance = 0}, 150);
    ASSERT_EQ(s.stats.size(), 150u);
    int accelerated = 0;
    for (std::size_t k = 1; k < s.stats.size(); ++k) {
      EXPECT_LE(s.stats[k].energy, s.stats[k - 1].energy * (1 + 1e-13) + 1e-300)
          << "iteration " << k + 1;
      accelerated += s.stats[k].accelerated;
    }
    EXPECT_FALSE(s.stats[0].accelerated);  // no history yet
    EXPECT_GT(accelerated, 75) << "Anderson steps were nearly always refused";
  }
}

TEST(Anderson, ConvergesToThePlainResultInFarFewerIterations) {
  const Problem p = tubeBend();
  const auto model = arap::buildModel(p.mesh, p.scenario.weights, p.scenario.energy);
  const Solved plain = solve(model, p.scenario.constraints, {.acceleration = Acceleration::None});
  const Solved fast =
      solve(model, p.scenario.constraints, {.acceleration = Acceleration::Anderson});
  ASSERT_TRUE(plain.converged);
  ASSERT_TRUE(fast.converged);
  EXPECT_LT(rmsOverDiagonal(fast.positions, plain.positions), 1e-7);
  EXPECT_LT(fast.stats.size() * 3, plain.stats.size())
      << fast.stats.size() << " accelerated against " << plain.stats.size() << " plain";
}

// L-BFGS (the global step as its preconditioner, a line search on the energy): the energy
// never rises, many steps are quasi-Newton ones, and the run ends where plain iterations do,
// in far fewer iterations.
TEST(Lbfgs, EnergyNeverRisesAndConvergesToThePlainResult) {
  // Long enough (a 1.5k-vertex tube) for the run to be mostly past its plain settling steps.
  const arap::Mesh tube = arap::makeTube(64, 24);
  const arap::Scenario scenario = arap::makeBendScenario(tube);
  for (auto energy : {EnergyType::Spokes, EnergyType::SpokesAndRims}) {
    const auto model = arap::buildModel(tube, WeightType::CotanClamped, energy);
    const Solved plain = solve(model, scenario.constraints, {.acceleration = Acceleration::None});
    const Solved fast = solve(model, scenario.constraints, {.acceleration = Acceleration::Lbfgs});
    const std::string what(arap::toString(energy));
    ASSERT_TRUE(plain.converged) << what;
    ASSERT_TRUE(fast.converged) << what;
    int accelerated = 0;
    for (std::size_t k = 1; k < fast.stats.size(); ++k) {
      EXPECT_LE(fast.stats[k].energy, fast.stats[k - 1].energy * (1 + 1e-13) + 1e-300)
          << what << ", iteration " << k + 1;
      accelerated += fast.stats[k].accelerated;
    }
    // The first steps after the change are plain ones (until the residual has fallen a
    // thousandfold); of the rest, most are L-BFGS's.
    EXPECT_GT(3 * accelerated, static_cast<int>(fast.stats.size())) << what;
    EXPECT_LT(rmsOverDiagonal(fast.positions, plain.positions), 1e-7) << what;
    EXPECT_LT(fast.stats.size() * 3, plain.stats.size())
        << what << ": " << fast.stats.size() << " L-BFGS against " << plain.stats.size()
        << " plain";
  }
}

// A small move of the targets alone (a drag's frame) keeps L-BFGS's curvature pairs once its
// steps have begun: after one plain step it steps again at once, where a change of constraints
// or pose waits nine plain iterations or more, and it still ends where a fresh run from the
// same pose does. A large move (a typed transform) waits as after any change.
TEST(Lbfgs, ASmallMoveOfTargetsKeepsTheCurvaturePairs) {
  const arap::Mesh tube = arap::makeTube(64, 24);
  const arap::Scenario scenario = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  const auto partWay = [&](double a) {
    arap::Constraints c = scenario.constraints;
    c.handles[0].transform.translate *= a;
    c.handles[0].transform.degrees *= a;
    return c;
  };
  auto local = arap::makeCpuLocalStep(model);
  const arap::DeformerOptions options{.acceleration = Acceleration::Lbfgs};
  arap::Deformer carried(model, *local, options);
  ASSERT_TRUE(carried.setConstraints(partWay(0.9995)).ok());
  carried.run(20000);
  ASSERT_TRUE(carried.converged());
  const arap::Positions start = carried.positions();
  const int pairs = carried.lbfgsPairs();
  ASSERT_GT(pairs, 1);

  carried.setTargets(scenario.constraints);
  EXPECT_FALSE(carried.converged());  // the stopping rule starts over
  EXPECT_EQ(carried.lbfgsPairs(), pairs);
  std::vector<arap::IterationStats> stats = carried.run(20000);
  ASSERT_TRUE(carried.converged());
  ASSERT_GT(stats.size(), 3u);
  EXPECT_LT(stats[0].residual, 1e-4);  // a small move, as a frame of a drag
  EXPECT_FALSE(stats[0].accelerated);  // along the move's jump: a plain step
  EXPECT_TRUE(stats[1].accelerated || stats[2].accelerated)
      << "no L-BFGS step right after the move: the pairs were not kept";
  for (std::size_t k = 1; k < stats.size(); ++k)
    EXPECT_LE(stats[k].energy, stats[k - 1].energy * (1 + 1e-13) + 1e-300) << "iteration " << k;

  // A fresh run of the same problem from the same pose: no pairs, the usual wait.
  arap::Deformer fresh(model, *local, options);
  ASSERT_TRUE(fresh.setConstraints(scenario.constraints).ok());
  fresh.setPositions(start);
  EXPECT_EQ(fresh.lbfgsPairs(), 0);
  const std::vector<arap::IterationStats> freshStats = fresh.run(20000);
  ASSERT_TRUE(fresh.converged());
  for (int k = 0; k < 9; ++k) EXPECT_FALSE(freshStats[k].accelerated) << "iteration " << k;
  EXPECT_LT(rmsOverDiagonal(carried.positions(), fresh.positions()), 1e-7);

  // Back to half way: a large move, whose first residual is above the wait's floor.
  carried.setTargets(partWay(0.5));
  stats = carried.run(20000);
  ASSERT_TRUE(carried.converged());
  ASSERT_GT(stats.size(), 10u);
  EXPECT_GT(stats[0].residual, 1e-4);
  for (int k = 0; k < 9; ++k) EXPECT_FALSE(stats[k].accelerated) << "iteration " << k;
}

// Plain iterations contract slowly, so their steps get small long before the pose is close:
// a run that reports convergence must be within (a small multiple of) its tolerance of the
// solution, which a test on the step or on the energy change alone would not give.
// The deformer refuses an extrapolation that points uphill without fitting it, judging the
// slope of E(x) = min_R E(x, R) at x along a step d by the sign of −(G(x) − x)ᵀ L_ff d. The
// slope is that times a constant of the energy's definition (4 for spokes: each edge is in the
// sums of both its ends; 6 for spokes and rims: and in those of the two opposite corners).
// Check it against central differences of the energy.
TEST(Anderson, SlopeAlongAStepIsAMultipleOfTheResidualsFormWithLff) {
  const Problem p = tubeBend();
  for (auto [energy, factor] :
       {std::pair{EnergyType::Spokes, 4.0}, {EnergyType::SpokesAndRims, 6.0}}) {
    const auto model = arap::buildModel(p.mesh, p.scenario.weights, energy);
    auto local = arap::makeCpuLocalStep(model);
    arap::Deformer d(model, *local, {.acceleration = Acceleration::None});
    ASSERT_TRUE(d.setConstraints(p.scenario.constraints).ok());
    d.run(3, 0.0);  // somewhere along the way, not at the rest pose nor at the solution
    const arap::Positions x = d.positions();
    d.iterate();
    const arap::Positions g = d.positions();  // G(x)
    const auto& system = *d.system();
    const auto& free = system.freeVertices();
    const auto n = static_cast<Eigen::Index>(free.size());
    arap::FreeVectors step(n, 3), direction(n, 3);
    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    for (Eigen::Index k = 0; k < n; ++k) {
      const auto v = free[static_cast<std::size_t>(k)];
      for (int c = 0; c < 3; ++c) {
        step(k, c) = g(v, c) - x(v, c);
        direction(k, c) = normal(rng);
      }
    }
    // Along a random direction and along the plain step itself (which must be downhill).
    for (const arap::FreeVectors* dir : {&direction, &step}) {
      const double predicted = -factor * system.form(step, *dir);
      const double h = 1e-6 * arap::boundingBoxDiagonal(x) / dir->norm();
      auto energyAt = [&](double t) {
        arap::Positions moved = x;
        for (Eigen::Index k = 0; k < n; ++k)
          moved.row(free[static_cast<std::size_t>(k)]) += t * dir->row(k);
        d.setPositions(moved);
        return d.energy();
      };
      const double measured = (energyAt(h) - energyAt(-h)) / (2 * h);
      EXPECT_NEAR(predicted, measured, 1e-5 * std::abs(measured))
          << "energy " << arap::toString(energy) << (dir == &step ? ", along G(x) − x" : "");
      if (dir == &step) {
        EXPECT_LT(predicted, 0);
      }
    }
  }
}

// On dino (14k vertices) the bend benchmark meets stretches where every extrapolation points
// uphill: those are refused without a local step, and the energy still never rises.
TEST(Anderson, UphillExtrapolationsAreRefusedWithoutALocalStep) {
  if (!test::haveShared()) GTEST_SKIP() << "needs ../shared";
  auto mesh = arap::readMesh(test::sharedDir() / "meshes" / "dino.obj");
  ASSERT_TRUE(mesh.ok());
  const auto scenario = arap::makeBendScenario(*mesh);
  const auto model = arap::buildModel(*mesh, WeightType::CotanClamped, EnergyType::Spokes);
  auto local = arap::makeCpuLocalStep(model);
  struct Counting final : arap::LocalStep {
    arap::LocalStep& inner;
    int fits = 0;
    explicit Counting(arap::LocalStep& s) : inner(s) {}
    std::string name() const override { return inner.name(); }
    void fit(const arap::Positions& p, const arap::FitRequest& r) override {
      ++fits;
      inner.fit(p, r);
    }
    double precision() const override { return inner.precision(); }
  } counting(*local);
  arap::Deformer d(model, counting, {.acceleration = Acceleration::Anderson, .tolerance = 0});
  ASSERT_TRUE(d.setConstraints(scenario.constraints).ok());
  int uphill = 0;
  double last = d.energy();
  for (int k = 0; k < 200; ++k) {
    const int before = counting.fits;
    const auto stats = d.iterate();
    if (stats.uphill) {
      ++uphill;
      EXPECT_FALSE(stats.accelerated);
      EXPECT_EQ(counting.fits - before, 1) << "iteration " << k + 1;  // the plain image's fit
    }
    EXPECT_LE(stats.energy, last * (1 + 1e-13)) << "iteration " << k + 1;
    last = stats.energy;
  }
  EXPECT_GT(uphill, 10);
}

TEST(StoppingRule, AConvergedRunIsWithinItsTolerance) {
  const Problem p = tubeBend();
  const auto model = arap::buildModel(p.mesh, p.scenario.weights, p.scenario.energy);
  const Solved exact = solve(model, p.scenario.constraints,
                             {.acceleration = Acceleration::Anderson, .tolerance = 1e-13});
  ASSERT_TRUE(exact.converged);
  for (auto acceleration : {Acceleration::None, Acceleration::Anderson})
    for (double tolerance : {1e-4, 1e-6}) {
      const Solved s = solve(model, p.scenario.constraints,
                             {.acceleration = acceleration, .tolerance = tolerance});
      ASSERT_TRUE(s.converged);
      EXPECT_LT(rmsOverDiagonal(s.positions, exact.positions), 3 * tolerance)
          << arap::toString(acceleration) << " at " << tolerance << " after " << s.stats.size();
    }
}

TEST(StoppingRule, EstimatesTheDistanceFromTheContractionRate) {
  // Residuals of a linear iteration with rate 0.99: r_k = 0.99^k. Its distance to the fixed
  // point is r_k / 0.01, so a tolerance of 1e-6 needs r_k ≤ 1e-8, not ≤ 1e-6.
  arap::ConvergenceMonitor monitor(1e-6);
  int k = 0;
  while (!monitor.add(std::pow(0.99, k)) && k < 100000) ++k;
  EXPECT_LE(std::pow(0.99, k) / 0.01, 1.01e-6);
  EXPECT_GT(std::pow(0.99, k - 3) / 0.01, 1e-6);
  // Stagnating residuals (a rate of 1) never pass unless they are round-off.
  arap::ConvergenceMonitor stuck(1e-6);
  for (int j = 0; j < 100; ++j) EXPECT_FALSE(stuck.add(1e-7));
  arap::ConvergenceMonitor roundOff(1e-6);
  for (int j = 0; j < 9; ++j) roundOff.add(1e-15);
  EXPECT_FALSE(roundOff.converged());  // not before the tenth iteration
  roundOff.add(1e-15);
  EXPECT_TRUE(roundOff.converged());
  // Tolerance 0 never stops.
  arap::ConvergenceMonitor never(0);
  for (int j = 0; j < 10; ++j) EXPECT_FALSE(never.add(0.0));
}

// An accelerated sequence's residuals can fall faster than its distance to the fixed point: the
// rule also takes the plain map's own contraction along the steps, when the deformer gives it.
TEST(StoppingRule, TakesThePlainMapsRateWhenItIsSlower) {
  // Residuals falling at 0.8 an iteration, the plain map contracting at 0.999 along the steps:
  // the distance is about r_k / 0.001, so 1e-8 needs r_k ≤ 1e-11.
  arap::ConvergenceMonitor monitor(1e-8);
  int k = 0;
  while (!monitor.add(1e-4 * std::pow(0.8, k), 0.999) && k < 1000) ++k;
  EXPECT_LE(1e-4 * std::pow(0.8, k) / 1e-3, 1.01e-8);
  EXPECT_GT(1e-4 * std::pow(0.8, k - 3) / 1e-3, 1e-8);
  // Without the plain rate, or with one of 1 or more (no contraction along that step: left
  // out), the residuals' own rate decides (r_k / 0.2 ≤ 1e-8).
  for (double plain : {-1.0, 1.5}) {
    arap::ConvergenceMonitor residualsOnly(1e-8);
    k = 0;
    while (!residualsOnly.add(1e-4 * std::pow(0.8, k), plain) && k < 1000) ++k;
    EXPECT_LE(1e-4 * std::pow(0.8, k) / 0.2, 1.01e-8) << plain;
    EXPECT_GT(1e-4 * std::pow(0.8, k - 3) / 0.2, 1e-8) << plain;
  }
}

// At the default tolerance an Anderson run on a tube stops within it of the fixed point. Judged
// by the residuals' rate alone it stopped 2.0e-8 of the diagonal from it here.
TEST(StoppingRule, AnAcceleratedRunAtTheDefaultToleranceIsWithinIt) {
  const arap::Mesh tube = arap::makeTube(96, 32);
  const arap::Scenario s = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, s.energy);
  const Solved exact =
      solve(model, s.constraints, {.acceleration = Acceleration::Anderson, .tolerance = 1e-13});
  ASSERT_TRUE(exact.converged);
  const Solved run = solve(model, s.constraints, {.acceleration = Acceleration::Anderson});
  ASSERT_TRUE(run.converged);
  EXPECT_LT(rmsOverDiagonal(run.positions, exact.positions), arap::kDefaultTolerance)
      << "after " << run.stats.size() << " iterations";
}

// After a change the first iterations decay fast (the pose was near the old solution) and say
// nothing of the slow modes that follow: no verdict before a full span of history.
TEST(StoppingRule, NeverStopsOnAShortHistory) {
  arap::ConvergenceMonitor monitor(1e-8);
  // Residuals that fall by 1e3 an iteration for three iterations, then at a rate of 0.999
  // (1e-10 / (1 − 0.999) = 1e-7 from the solution): a rule that judged the rate over the
  // first iterations stopped at the third; one over the last five stopped at the sixth.
  double r = 1e-4;
  for (int k = 0; k < 40; ++k) {
    EXPECT_FALSE(monitor.add(r)) << "iteration " << k + 1;
    r *= k < 2 ? 1e-3 : 0.999;
  }
  // After a reset the history starts again: a sequence that passes from its sixth iteration
  // on converges at the tenth, the first with a rate from after the first five.
  arap::ConvergenceMonitor loose(1.0);
  for (int k = 0; k < 3; ++k) loose.add(1.0);
  loose.reset();
  int k = 0;
  while (!loose.add(std::pow(0.5, k))) ++k;
  EXPECT_EQ(k + 1, 10);
}

// A float step (precision 1.2e-7) reports when the residual reaches its noise without meeting
// the tolerance, so that its owner can finish in double; a double step never does.
TEST(StoppingRule, SaysWhenACoarseStepReachesItsRoundOff) {
  arap::ConvergenceMonitor coarse(1e-8);
  coarse.setPrecision(1.2e-7);
  for (int k = 0; k < 6; ++k) {
    coarse.add(1e-3 * std::pow(0.5, k));
    EXPECT_FALSE(coarse.needsPrecision()) << k;
  }
  coarse.add(1e-6);  // within 10× the round-off
  EXPECT_TRUE(coarse.needsPrecision());
  // Stalled above that, at a rate ≥ 1, within 1000× the round-off.
  arap::ConvergenceMonitor stalled(1e-8);
  stalled.setPrecision(1.2e-7);
  for (int k = 0; k < 8; ++k) stalled.add(5e-5);
  EXPECT_TRUE(stalled.needsPrecision());
  arap::ConvergenceMonitor exact(1e-8);
  for (int k = 0; k < 8; ++k) exact.add(1e-15 * (k + 1));
  EXPECT_FALSE(exact.needsPrecision());
}

// Meshes with negative cotangent weights, where the energy has more than one basin: a tube with
// its rings' vertices jittered along and around the axis (obtuse triangles everywhere), the
// same tube long and thin, and a tube with every other ring turned by half a side (long
// isosceles triangles). The default (accelerated) run must end no higher than 1000 plain
// iterations go, at a fixed point of the plain map.
arap::Mesh jitteredTube(int segments, int sides, double amount, unsigned seed) {
  arap::Mesh m = arap::makeTube(segments, sides);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amount, amount);
  const double step = 2.0 / segments, turn = 2.0 * std::numbers::pi / sides;
  for (int r = 1; r < segments; ++r)
    for (int k = 0; k < sides; ++k) {
      auto p = m.positions.row(r * sides + k);
      const double phi = std::atan2(p(2), p(1)) + u(rng) * turn, radius = 0.25;
      p << p(0) + u(rng) * step, radius * std::cos(phi), radius * std::sin(phi);
    }
  return m;
}

arap::Mesh twistedTube(int segments, int sides) {
  arap::Mesh m = arap::makeTube(segments, sides);
  const double turn = std::numbers::pi / sides;
  for (int r = 1; r < segments; r += 2)
    for (int k = 0; k < sides; ++k) {
      auto p = m.positions.row(r * sides + k);
      const double phi = std::atan2(p(2), p(1)) + turn;
      p << p(0), 0.25 * std::cos(phi), 0.25 * std::sin(phi);
    }
  return m;
}

TEST(Anderson, KeepsThePlainIterationsBasinWithNegativeWeights) {
  const std::pair<const char*, arap::Mesh> meshes[] = {
      {"jittered", jitteredTube(40, 16, 0.4, 3)},
      {"jittered, thin", jitteredTube(80, 8, 0.45, 11)},
      {"twisted", twistedTube(30, 10)},
  };
  for (const auto& [name, mesh] : meshes) {
    auto scenario = arap::makeBendScenario(mesh, 0.1, 70.0);
    for (auto energy : {EnergyType::Spokes, EnergyType::SpokesAndRims}) {
      const auto model = arap::buildModel(mesh, WeightType::Cotan, energy);
      const auto negative = std::count_if(model.edgeWeights.begin(), model.edgeWeights.end(),
                                          [](double w) { return w < 0; });
      ASSERT_GT(negative, 0) << name << ": the mesh was meant to have negative weights";
      const Solved plain = solve(model, scenario.constraints,
                                 {.acceleration = Acceleration::None, .tolerance = 0}, 1000);
      const double plainEnergy = plain.stats.back().energy;
      for (auto acceleration : {Acceleration::Anderson, Acceleration::Lbfgs}) {
        const Solved fast = solve(model, scenario.constraints, {.acceleration = acceleration});
        const std::string what = std::string(name) + ", " + std::string(arap::toString(energy)) +
                                 ", " + std::string(arap::toString(acceleration));
        ASSERT_TRUE(fast.converged) << what;
        EXPECT_LE(fast.stats.back().energy, plainEnergy + 1e-6 * std::abs(plainEnergy))
            << what << ": " << fast.stats.size() << " accelerated iterations";
        // A fixed point: one more plain step barely moves it.
        auto local = arap::makeCpuLocalStep(model);
        arap::Deformer check(model, *local, {.acceleration = Acceleration::None});
        ASSERT_TRUE(check.setConstraints(scenario.constraints).ok());
        check.setPositions(fast.positions);
        EXPECT_LT(check.iterate().residual, 1e-8) << what;
      }
    }
  }
}

// Converged results equal CGAL's 1000-iteration results where the weights are non-negative,
// with and without acceleration.
class SharedReference : public ::testing::TestWithParam<std::string> {};

TEST_P(SharedReference, ConvergedResultMatchesWithAndWithoutAcceleration) {
  ARAP_REQUIRE_SHARED();
  const Problem p = loadShared(test::sharedDir() / "scenarios" / (GetParam() + ".json"));
  auto reference = arap::readMesh(test::sharedDir() / "reference" / (GetParam() + "_1000.obj"));
  ASSERT_TRUE(reference.ok());
  const auto model = arap::buildModel(p.mesh, p.scenario.weights, p.scenario.energy);
  for (auto acceleration : {Acceleration::None, Acceleration::Anderson, Acceleration::Lbfgs}) {
    const Solved s = solve(model, p.scenario.constraints, {.acceleration = acceleration});
    ASSERT_TRUE(s.converged);
    EXPECT_LT(rmsOverDiagonal(s.positions, reference->positions), 1e-6)
        << arap::toString(acceleration);
    for (std::size_t k = 1; k < s.stats.size(); ++k)
      ASSERT_LE(s.stats[k].energy, s.stats[k - 1].energy * (1 + 1e-13)) << "iteration " << k + 1;
  }
}

INSTANTIATE_TEST_SUITE_P(NonNegativeWeights, SharedReference,
                         ::testing::Values("bar1_bend", "armadillo_1k_bend",
                                           "cactus_highres_bend"));

// sr_arap (Levi & Gotsman 2014): the three shared scenarios against CGAL's SRE_ARAP.
class SmoothRotationReference : public ::testing::TestWithParam<std::string> {};

TEST_P(SmoothRotationReference, ConvergedResultMatchesCgal) {
  ARAP_REQUIRE_SHARED();
  const auto path = test::sharedDir() / "sr_scenarios" / (GetParam() + "_sr.json");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const Problem p = loadShared(path);
  ASSERT_EQ(p.scenario.energy, EnergyType::SrArap);
  auto reference =
      arap::readMesh(test::sharedDir() / "reference" / (GetParam() + "_sr_converged.obj"));
  ASSERT_TRUE(reference.ok());
  const auto model =
      arap::buildModel(p.mesh, p.scenario.weights, p.scenario.energy, p.scenario.srAlpha);
  const Solved s = solve(model, p.scenario.constraints, {.acceleration = Acceleration::Anderson});
  ASSERT_TRUE(s.converged);
  EXPECT_LT(rmsOverDiagonal(s.positions, reference->positions), 1e-5);
  EXPECT_GT(s.stats.back().energy, 0);
}

INSTANTIATE_TEST_SUITE_P(Shared, SmoothRotationReference,
                         ::testing::Values("bar1_bend", "armadillo_1k_bend",
                                           "cactus_highres_bend"));

TEST(SmoothRotation, AlphaZeroIsSpokes) {
  const Problem p = tubeBend();
  const auto spokes = arap::buildModel(p.mesh, p.scenario.weights, EnergyType::Spokes);
  const auto sr = arap::buildModel(p.mesh, p.scenario.weights, EnergyType::SrArap, 0.0);
  const arap::DeformerOptions options{.acceleration = Acceleration::None, .tolerance = 0};
  const Solved a = solve(spokes, p.scenario.constraints, options, 40);
  const Solved b = solve(sr, p.scenario.constraints, options, 40);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.stats.back().energy, b.stats.back().energy);
}

// Mean angle between the rotations of neighbouring vertices, fitted at the converged pose.
double meanNeighbourAngle(const arap::ArapModel& model, const arap::Positions& pose) {
  auto local = arap::makeCpuLocalStep(model);
  arap::Rotations rot;
  for (int k = 0; k < 50; ++k) local->fit(pose, {.rotations = &rot});  // settle sr's rotations
  const auto& t = model.topology;
  double sum = 0;
  std::size_t count = 0;
  for (std::uint32_t i = 0; i < t.vertexCount(); ++i)
    for (auto e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      using M = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
      const Eigen::Matrix3d relative =
          M(rot.row(i).data()).transpose() * M(rot.row(t.neighbors[e]).data());
      sum += Eigen::AngleAxisd(relative).angle();
      ++count;
    }
  return sum / static_cast<double>(count);
}

TEST(SmoothRotation, LargerAlphaSpreadsTheBend) {
  const Problem p = tubeBend();
  double previous = 1e300;
  for (double alpha : {0.0, 0.05, 0.5}) {
    const auto model = arap::buildModel(p.mesh, p.scenario.weights, EnergyType::SrArap, alpha);
    const Solved s = solve(model, p.scenario.constraints, {.tolerance = 1e-9});
    ASSERT_TRUE(s.converged) << alpha;
    const double angle = meanNeighbourAngle(model, s.positions);
    EXPECT_LT(angle, previous) << "alpha " << alpha;
    previous = angle;
  }
}

// The warm-started fit gives the robust fit's answer from any start: near, far, reflected or
// rank-deficient covariances.
TEST(ClosestRotationNear, AgreesWithTheRobustFit) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  for (int k = 0; k < 400; ++k) {
    Eigen::Matrix3d s;
    for (int i = 0; i < 9; ++i) s.data()[i] = g(rng);
    if (k % 4 == 1) {  // a flat one-ring
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Vector3d sigma = svd.singularValues();
      sigma[2] = 0;
      s = svd.matrixU() * sigma.asDiagonal() * svd.matrixV().transpose();
    }
    const Eigen::Matrix3d expected = arap::closestRotation(s);
    // From far away, and from nearby (what the local step sees from one iteration to the next).
    Eigen::Quaterniond far(g(rng), g(rng), g(rng), g(rng));
    far.normalize();
    Eigen::Quaterniond near =
        Eigen::Quaterniond(expected) *
        Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()));
    for (Eigen::Quaterniond guess : {far, near}) {
      const Eigen::Matrix3d r = arap::closestRotationNear(s, guess);
      EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
      EXPECT_GE((r * s).trace(), (expected * s).trace() - 1e-12 * s.norm()) << "case " << k;
      EXPECT_LT((Eigen::Matrix3d(guess.toRotationMatrix()) - r).norm(), 1e-12);
    }
  }
}

// From the identity on a mirrored pose the gradient is zero at a saddle of tr(R S): the fit must
// not stop there.
TEST(ClosestRotationNear, DoesNotStopAtASaddle) {
  const Eigen::Matrix3d s = Eigen::Vector3d(-1, -2, 3).asDiagonal();
  Eigen::Quaterniond guess = Eigen::Quaterniond::Identity();
  const Eigen::Matrix3d r = arap::closestRotationNear(s, guess);
  EXPECT_NEAR((r * s).trace(), 6.0, 1e-12);  // a half turn about z
}

}  // namespace

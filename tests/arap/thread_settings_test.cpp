// The library sets what CHOLMOD's factorizations want of OpenMP and OpenBLAS only around its
// own calls (arap/src/core/thread_settings.hpp): a program that links it keeps its own settings.
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <dlfcn.h>

#include "arap/generate.hpp"
#include "arap/scenario.hpp"
#include "arap/system.hpp"

namespace {

using arap::EnergyType;
using arap::WeightType;

// The runtimes CHOLMOD loaded, looked up as the library does; absent ones skip the test.
struct Runtimes {
  int (*getLevels)() = nullptr;
  void (*setLevels)(int) = nullptr;
  int (*getBlas)() = nullptr;
  void (*setBlas)(int) = nullptr;
  Runtimes() {
    getLevels = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
    setLevels = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
    getBlas = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    setBlas = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  }
  bool complete() const { return getLevels && setLevels && getBlas && setBlas; }
};

// Builds `kind` for the bend of `tube` and solves once; the solve must give finite positions.
void buildAndSolve(const arap::Mesh& tube, arap::SolverKind kind, const char* expectedSolver) {
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  const auto mask = bend.constraints.constrainedMask(model.rest.vertexCount());
  auto system = arap::System::build(model, mask, kind);
  ASSERT_TRUE(system.ok()) << system.error().message;
  if (expectedSolver) {
    ASSERT_EQ((*system)->solverName(), expectedSolver);
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(-1, 1);
  arap::FreeVectors b(static_cast<Eigen::Index>((*system)->freeCount()), 3), x;
  for (Eigen::Index k = 0; k < b.size(); ++k) b.data()[k] = uniform(rng);
  (*system)->solve(b, x);
  ASSERT_TRUE(x.allFinite());
}

// Values no default has: OpenBLAS defaults to the core count and the library wants 1;
// libgomp's max-active-levels defaults to 1 and the library wants 0.
constexpr int kBlasThreads = 3;
constexpr int kLevels = 5;

TEST(ThreadSettings, AFactorizationAndASolveLeaveTheProcessSettingsAsTheyWere) {
  const Runtimes rt;
  if (!rt.complete()) GTEST_SKIP() << "CHOLMOD without OpenMP or OpenBLAS in this process";
  rt.setBlas(kBlasThreads);
  rt.setLevels(kLevels);
  ASSERT_EQ(rt.getBlas(), kBlasThreads);
  ASSERT_EQ(rt.getLevels(), kLevels);

  // Supernodal (BLAS and OpenMP inside CHOLMOD) on a whole factor, then the factorization in
  // halves of a mesh past 40k vertices (its halves factored and ordered on the pool's threads).
  buildAndSolve(arap::makeTube(40, 16), arap::SolverKind::Cholmod, "cholmod-supernodal");
  EXPECT_EQ(rt.getBlas(), kBlasThreads);
  EXPECT_EQ(rt.getLevels(), kLevels);
  buildAndSolve(arap::makeTube(420, 120), arap::SolverKind::Cholmod, "cholmod-supernodal-halves");
  EXPECT_EQ(rt.getBlas(), kBlasThreads);
  EXPECT_EQ(rt.getLevels(), kLevels);
  buildAndSolve(arap::makeTube(420, 120), arap::SolverKind::Auto, nullptr);
  EXPECT_EQ(rt.getBlas(), kBlasThreads);
  EXPECT_EQ(rt.getLevels(), kLevels);

  // The ordering alone is a library call too.
  const auto model =
      arap::buildModel(arap::makeTube(420, 120), WeightType::CotanClamped, EnergyType::Spokes);
  EXPECT_FALSE(arap::computeOrdering(model)->order.empty());
  EXPECT_EQ(rt.getBlas(), kBlasThreads);
  EXPECT_EQ(rt.getLevels(), kLevels);
}

// Two threads factoring at once: OpenBLAS's count is one per process, so it must come back to
// what it was before either began however their calls interleave; OpenMP's setting is per
// thread, so each thread must find its own again.
TEST(ThreadSettings, FactorizationsOnTwoThreadsAtOnceRestoreEachSetting) {
  const Runtimes rt;
  if (!rt.complete()) GTEST_SKIP() << "CHOLMOD without OpenMP or OpenBLAS in this process";
  rt.setBlas(kBlasThreads);
  rt.setLevels(kLevels);
  const auto tube = arap::makeTube(40, 16);
  std::vector<int> wrongLevels(2, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      const int mine = 7 + t;
      rt.setLevels(mine);
      for (int round = 0; round < 20; ++round) {
        buildAndSolve(tube, arap::SolverKind::Cholmod, "cholmod-supernodal");
        if (rt.getLevels() != mine) ++wrongLevels[static_cast<std::size_t>(t)];
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(wrongLevels, std::vector<int>(2, 0));
  EXPECT_EQ(rt.getBlas(), kBlasThreads);
  EXPECT_EQ(rt.getLevels(), kLevels);
}

}  // namespace

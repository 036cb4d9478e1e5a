// The partitioned factorization (arap/src/core/system.cpp, PartitionedSystem): a tree of plane cuts
// whose leaves are factored on the pool and joined through their separators' Schur
// complements. Every partition count must solve as Eigen's LDLᵀ and as the whole factor do, the
// count must follow the thread budget, and solving twice must give the same bits.
#include <algorithm>
#include <random>
#include <span>
#include <string>

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/scenario.hpp"
#include "arap/system.hpp"

namespace {

using arap::EnergyType;
using arap::WeightType;

std::uint64_t total(const arap::SparsityImage& image) {
  std::uint64_t sum = 0;
  for (auto c : image.counts) sum += c;
  return sum;
}

arap::FreeVectors randomRhs(std::size_t rows) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(-1, 1);
  arap::FreeVectors b(static_cast<Eigen::Index>(rows), 3);
  for (Eigen::Index k = 0; k < b.size(); ++k) b.data()[k] = uniform(rng);
  return b;
}

// The largest relative difference over the three columns between `x` and `expected`.
double difference(const arap::FreeVectors& x, const arap::FreeVectors& expected) {
  double worst = 0;
  for (int c = 0; c < 3; ++c)
    worst = std::max(worst, (x.col(c) - expected.col(c)).norm() / expected.col(c).norm());
  return worst;
}

std::string expectedSuffix(std::size_t partitions) {
  if (partitions == 2) return "-halves";
  std::string suffix = "-partitioned-";
  return suffix += std::to_string(partitions);
}

// Builds the system of `mask` for 1, 2, 4 and 8 partitions (a Halves ordering and a thread
// budget of that many) and checks each against Eigen's solution and the whole CHOLMOD factor.
void checkPartitionCounts(const arap::ArapModel& model, std::span<const std::uint8_t> mask) {
  auto eigen = arap::System::build(model, mask, arap::SolverKind::Eigen);
  ASSERT_TRUE(eigen.ok()) << eigen.error().message;
  const arap::FreeVectors b = randomRhs((*eigen)->freeCount());
  arap::FreeVectors expected, whole;
  (*eigen)->solve(b, expected);
  auto amd = arap::System::build(model, mask, arap::SolverKind::Auto,
                                 arap::computeOrdering(model, arap::OrderingMethod::Amd));
  ASSERT_TRUE(amd.ok()) << amd.error().message;
  if ((*amd)->solverName() == "eigen-simplicial-ldlt") GTEST_SKIP() << "no CHOLMOD";
  (*amd)->solve(b, whole);
  ASSERT_LT(difference(whole, expected), 1e-10);

  for (const unsigned count : {1u, 2u, 4u, 8u}) {
    SCOPED_TRACE("partitions " + std::to_string(count));
    const arap::SolverOptions options{.threads = count};
    const auto ordering = arap::computeOrdering(model, arap::OrderingMethod::Halves, options);
    ASSERT_EQ(ordering->partitions, std::max(2u, count));
    for (const auto kind : {arap::SolverKind::Auto, arap::SolverKind::Cholmod}) {
      auto system = arap::System::build(model, mask, kind, ordering, options);
      ASSERT_TRUE(system.ok()) << system.error().message;
      EXPECT_EQ((*system)->partitions(), count) << (*system)->solverName();
      if (count > 1) {
        EXPECT_NE((*system)->solverName().find(expectedSuffix(count)), std::string::npos)
            << (*system)->solverName();
        // (A whole factor's count is CHOLMOD's, before its conversion from supernodal form.)
        EXPECT_EQ(total((*system)->factorPattern()), (*system)->factorNonZeros());
      }
      arap::FreeVectors x, again;
      (*system)->solve(b, x);
      (*system)->solve(b, again);  // workspaces are reused
      EXPECT_TRUE(x == again) << "a second solve gave other bits";
      EXPECT_LT(difference(x, expected), 1e-10) << (*system)->solverName();
      EXPECT_LT(difference(x, whole), 1e-10) << (*system)->solverName();
    }
  }
}

// About 50k vertices: the size from which the Auto ordering partitions.
TEST(Partition, TubeSolvesAlikeForEveryPartitionCount) {
  const auto tube = arap::makeTube(420, 120);  // 50,400 vertices
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  checkPartitionCounts(model, bend.constraints.constrainedMask(tube.vertexCount()));
}

// A second component that lies wholly in one leaf never reaches a separator; it must solve as
// Eigen does however many partitions there are.
TEST(Partition, ComponentAwayFromTheSeparators) {
  const auto mesh = arap::makeTube(256, 96);  // 24.7k vertices, 2 long, 0.5 across
  const auto small = arap::makeTube(8, 8);
  const auto offset = static_cast<std::uint32_t>(mesh.vertexCount());
  arap::Mesh both;
  both.positions.resize(mesh.positions.rows() + small.positions.rows(), 3);
  both.positions << mesh.positions, small.positions;
  // A tenth the size, near one end of the tube and just beside it, where no cut passes.
  for (Eigen::Index v = offset; v < both.positions.rows(); ++v)
    both.positions.row(v) = 0.1 * both.positions.row(v) + Eigen::RowVector3d(-0.8, 0.35, 0);
  both.triangles.resize(mesh.triangles.rows() + small.triangles.rows(), 3);
  both.triangles << mesh.triangles, (small.triangles.array() + offset).matrix();
  auto bend = arap::makeBendScenario(mesh);
  bend.constraints.fixed.push_back(offset);  // anchors the small tube
  const auto model = arap::buildModel(both, WeightType::CotanClamped, EnergyType::Spokes);
  checkPartitionCounts(model, bend.constraints.constrainedMask(both.vertexCount()));
}

// The partition count follows the thread budget: the largest power of two not above it.
TEST(Partition, CountFollowsTheThreadBudget) {
  EXPECT_EQ((arap::SolverOptions{.threads = 1}).partitions(), 1u);
  EXPECT_EQ((arap::SolverOptions{.threads = 2}).partitions(), 2u);
  EXPECT_EQ((arap::SolverOptions{.threads = 3}).partitions(), 2u);
  EXPECT_EQ((arap::SolverOptions{.threads = 8}).partitions(), 8u);
  EXPECT_EQ((arap::SolverOptions{.threads = 12}).partitions(), 8u);
  EXPECT_EQ((arap::SolverOptions{.threads = 1000}).partitions(),
            arap::SolverOptions::kMaxPartitions);
  EXPECT_GE(arap::SolverOptions{}.partitions(), 1u);

  const auto tube = arap::makeTube(420, 120);
  const auto bend = arap::makeBendScenario(tube);
  const auto model = arap::buildModel(tube, WeightType::CotanClamped, EnergyType::Spokes);
  const auto mask = bend.constraints.constrainedMask(tube.vertexCount());
  for (const unsigned threads : {1u, 2u, 3u, 4u}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    const arap::SolverOptions options{.threads = threads};
    // The ordering made by the build itself (Auto: the tube is above cutFrom).
    auto system = arap::System::build(model, mask, arap::SolverKind::Auto, {}, options);
    ASSERT_TRUE(system.ok()) << system.error().message;
    if ((*system)->solverName() == "eigen-simplicial-ldlt") GTEST_SKIP() << "no CHOLMOD";
    EXPECT_EQ((*system)->partitions(), options.partitions()) << (*system)->solverName();
    EXPECT_EQ((*system)->orderingName(), threads == 1  ? "amd"
                                         : threads < 4 ? "halves+amd"
                                                       : "partitioned-4+amd");
  }
  // A deeper ordering is used to the budget's count; cutFrom decides whether Auto cuts.
  const auto eight =
      arap::computeOrdering(model, arap::OrderingMethod::Auto, arap::SolverOptions{.threads = 8});
  ASSERT_EQ(eight->partitions, 8u);
  auto four = arap::System::build(model, mask, arap::SolverKind::Auto, eight, {.threads = 4});
  ASSERT_TRUE(four.ok()) << four.error().message;
  EXPECT_EQ((*four)->partitions(), 4u);
  const auto uncut = arap::computeOrdering(model, arap::OrderingMethod::Auto,
                                           {.threads = 8, .cutFrom = tube.vertexCount() + 1});
  EXPECT_EQ(uncut->method, "amd");
  // A separator over maxSeparator refuses the cut: the tube's rings have 120 vertices.
  auto refused = arap::System::build(model, mask, arap::SolverKind::Auto, eight,
                                     {.threads = 8, .maxSeparator = 100});
  ASSERT_TRUE(refused.ok()) << refused.error().message;
  EXPECT_EQ((*refused)->partitions(), 1u);
}

}  // namespace

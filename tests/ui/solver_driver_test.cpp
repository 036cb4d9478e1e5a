// The solver driver: refactoring on a worker thread only when the constrained set changes.
#include <gtest/gtest.h>

#include "arap/scenario.hpp"
#include "engine/ui/solver_driver.hpp"

namespace engine::ui {
namespace {

struct Fixture {
  arap::ArapModel model =
      arap::buildModel(arap::makeTube(16, 8), arap::WeightType::Cotan, arap::EnergyType::Spokes);
  std::unique_ptr<arap::LocalStep> local = arap::makeCpuLocalStep(model);

  /// Left end fixed, right end (x ≥ 0.9) a handle moved by `dy`.
  arap::Constraints bend(double dy, double fixedBelow = -0.9) const {
    arap::Constraints c;
    arap::HandleGroup h;
    for (Eigen::Index v = 0; v < model.rest.positions.rows(); ++v) {
      const double x = model.rest.positions(v, 0);
      if (x <= fixedBelow) c.fixed.push_back(std::uint32_t(v));
      if (x >= 0.9) h.vertices.push_back(std::uint32_t(v));
    }
    h.transform.translate = {0, dy, 0};
    c.handles.push_back(h);
    return c;
  }
};

TEST(SolverDriver, RebuildsOnlyWhenTheConstrainedSetChanges) {
  Fixture f;
  SolverDriver driver(f.model, *f.local);
  EXPECT_FALSE(driver.following());
  EXPECT_EQ(driver.step(4).iterations, 0);  // nothing to solve yet

  driver.setConstraints(f.bend(0.2));
  EXPECT_TRUE(driver.rebuilding());
  driver.poll(true);
  EXPECT_FALSE(driver.rebuilding());
  EXPECT_TRUE(driver.following());
  EXPECT_EQ(driver.builds(), 1);
  EXPECT_EQ(driver.step(4).iterations, 4);

  driver.setConstraints(f.bend(0.3));  // targets only
  EXPECT_FALSE(driver.rebuilding());
  EXPECT_EQ(driver.builds(), 1);
  driver.step(2);
  const auto handle = f.bend(0.3).handles[0].vertices[0];
  EXPECT_NEAR(driver.positions()(handle, 1), f.model.rest.positions(handle, 1) + 0.3, 1e-12);

  // A new constrained set: the old system keeps serving until the new one is in.
  driver.setConstraints(f.bend(0.3, -0.5));
  EXPECT_TRUE(driver.rebuilding());
  EXPECT_FALSE(driver.following());
  driver.poll(true);
  EXPECT_EQ(driver.builds(), 2);
  EXPECT_TRUE(driver.following());
}

TEST(SolverDriver, RestoredPoseSurvivesTheRebuild) {
  // As an undo does: back to earlier constraints and the pose solved under them.
  Fixture f;
  SolverDriver driver(f.model, *f.local);
  driver.setConstraints(f.bend(0.2, -0.5));
  driver.poll(true);
  driver.step(10);
  const arap::Positions pose = driver.positions();
  driver.setConstraints(f.bend(0.2));
  driver.poll(true);
  driver.step(10);
  ASSERT_NE(driver.positions(), pose);
  driver.setConstraints(f.bend(0.2, -0.5));
  driver.restorePose(pose);
  driver.poll(true);
  EXPECT_EQ(driver.positions(), pose);
}

TEST(SolverDriver, ABuildOvertakenByAnotherEditIsDropped) {
  Fixture f;
  SolverDriver driver(f.model, *f.local);
  driver.setConstraints(f.bend(0.2));
  driver.poll(true);
  driver.setConstraints(f.bend(0.2, -0.5));  // starts a build...
  driver.setConstraints(f.bend(0.25));       // ...then back to the installed set
  EXPECT_TRUE(driver.following());
  driver.poll(true);  // the stale build is dropped, not installed
  EXPECT_EQ(driver.builds(), 1);
  EXPECT_TRUE(driver.following());
  driver.step(3);
  const auto handle = f.bend(0.25).handles[0].vertices[0];
  EXPECT_NEAR(driver.positions()(handle, 1), f.model.rest.positions(handle, 1) + 0.25, 1e-12);
}

TEST(SolverDriver, RefusedSystemIsReported) {
  Fixture f;
  SolverDriver driver(f.model, *f.local);
  arap::Constraints all;
  for (std::uint32_t v = 0; v < f.model.rest.vertexCount(); ++v) all.fixed.push_back(v);
  driver.setConstraints(all);  // no free vertex
  driver.poll(true);
  EXPECT_FALSE(driver.following());
  EXPECT_FALSE(driver.status().empty());
}

}  // namespace
}  // namespace engine::ui

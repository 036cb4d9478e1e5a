// The asynchronous solving session: it reaches what a synchronous run reaches, takes changes
// while it factors or iterates, stops when converged and resumes on a change.
#include "arap/session.hpp"

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "arap/local_step.hpp"
#include "arap/scenario.hpp"

namespace {

using namespace std::chrono_literals;

struct Fixture {
  arap::Mesh mesh = arap::makeTube(48, 16);
  arap::Scenario bend = arap::makeBendScenario(mesh);
  arap::ArapModel model =
      arap::buildModel(mesh, arap::WeightType::CotanClamped, arap::EnergyType::Spokes);
  std::unique_ptr<arap::LocalStep> sessionStep = arap::makeCpuLocalStep(model);
  std::unique_ptr<arap::LocalStep> syncStep = arap::makeCpuLocalStep(model);

  arap::Positions synchronous(const arap::Constraints& c, int iterations = 100000) {
    arap::Deformer d(model, *syncStep);
    EXPECT_TRUE(d.setConstraints(c).ok());
    d.run(iterations);
    EXPECT_TRUE(d.converged());
    return d.positions();
  }
};

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b);
}

TEST(Session, EqualsASynchronousRun) {
  Fixture f;
  arap::Session session(f.model, *f.sessionStep);
  session.setConstraints(f.bend.constraints);
  const auto done = session.wait();
  ASSERT_TRUE(done.error.empty()) << done.error;
  EXPECT_TRUE(done.converged);
  EXPECT_TRUE(done.idle);
  EXPECT_EQ(done.iterations, static_cast<int>(session.history().size()));
  // The same iterations in the same order: the same pose to the last bit.
  EXPECT_EQ(*done.positions, f.synchronous(f.bend.constraints));
}

TEST(Session, ChangeWhileFactoringDropsTheOvertakenBuild) {
  Fixture f;
  arap::Session session(f.model, *f.sessionStep);
  session.setConstraints(f.bend.constraints);
  // A different constrained set straight away, most likely while the first one is factored.
  const auto wider = arap::makeBendScenario(f.mesh, 0.2, 30);
  session.setConstraints(wider.constraints);
  const auto done = session.wait();
  ASSERT_TRUE(done.converged);
  ASSERT_TRUE(done.system);
  EXPECT_EQ(done.system->constrainedMask(),
            wider.constraints.constrainedMask(f.mesh.vertexCount()));
  EXPECT_LT(rmsOverDiagonal(*done.positions, f.synchronous(wider.constraints)), 1e-7);
}

TEST(Session, ChangeWhileIteratingRetargetsWithoutRefactoring) {
  Fixture f;
  arap::Session session(f.model, *f.sessionStep);
  session.setConstraints(f.bend.constraints);
  while (session.latest().iterations < 3) std::this_thread::sleep_for(1ms);
  auto moved = f.bend.constraints;
  moved.handles[0].transform.degrees = 70;
  moved.handles[0].transform.translate *= 0.5;
  session.setConstraints(moved);
  const auto done = session.wait();
  ASSERT_TRUE(done.converged);
  EXPECT_EQ(session.builds(), 1);  // same constrained set: targets only
  // Warm-started from a different pose, it still converges to the same solution.
  EXPECT_LT(rmsOverDiagonal(*done.positions, f.synchronous(moved)), 1e-7);
}

TEST(Session, StopsWhenConvergedAndResumesOnAChange) {
  Fixture f;
  arap::Session session(f.model, *f.sessionStep);
  session.setConstraints(f.bend.constraints);
  const auto first = session.wait();
  ASSERT_TRUE(first.converged);
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(session.latest().version, first.version) << "iterating after convergence";
  auto moved = f.bend.constraints;
  moved.handles[0].transform.degrees = 10;
  session.setConstraints(moved);
  const auto second = session.wait();
  EXPECT_TRUE(second.converged);
  EXPECT_GT(second.version, first.version);
  EXPECT_GT(second.iterations, 0);
  // An undo: back to the first pose, which is already converged for the first constraints.
  session.setConstraints(f.bend.constraints);
  session.setPose(*first.positions);
  const auto third = session.wait();
  EXPECT_TRUE(third.converged);
  EXPECT_LE(third.iterations, 4);
  EXPECT_LT(rmsOverDiagonal(*third.positions, *first.positions), 1e-8);
}

TEST(Session, ReportsRefusedConstraintsAndRecovers) {
  Fixture f;
  arap::Session session(f.model, *f.sessionStep);
  arap::Constraints bad = f.bend.constraints;
  bad.fixed.push_back(static_cast<std::uint32_t>(f.mesh.vertexCount() + 5));
  session.setConstraints(bad);
  auto s = session.wait();
  EXPECT_NE(s.error.find("out of range"), std::string::npos) << s.error;
  EXPECT_TRUE(s.idle);
  arap::Constraints none;  // nothing constrained: the system is refused
  session.setConstraints(none);
  s = session.wait();
  EXPECT_FALSE(s.error.empty());
  session.setConstraints(f.bend.constraints);
  s = session.wait();
  EXPECT_TRUE(s.error.empty()) << s.error;
  EXPECT_TRUE(s.converged);
}

TEST(Session, IterationLimitStopsTheWorker) {
  Fixture f;
  arap::SessionOptions options;
  options.deformer.tolerance = 0;  // never converged
  options.maxIterations = 9;
  arap::Session session(f.model, *f.sessionStep, options);
  session.setConstraints(f.bend.constraints);
  const auto done = session.wait();
  EXPECT_EQ(done.iterations, 9);
  EXPECT_FALSE(done.converged);
  EXPECT_EQ(session.history().size(), 9u);
}

TEST(Session, LatestNeverWaitsForTheWorker) {
  Fixture f;
  arap::Session session(f.model, *f.sessionStep);
  session.setConstraints(f.bend.constraints);
  // Many reads while it factors and iterates; each returns a complete pose.
  for (int k = 0; k < 200; ++k) {
    const auto s = session.latest();
    ASSERT_TRUE(s.positions);
    EXPECT_EQ(s.positions->rows(), f.model.rest.positions.rows());
  }
  session.wait();
}

}  // namespace

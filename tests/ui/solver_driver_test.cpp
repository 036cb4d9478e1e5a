// The solver driver: the editor's view of the solving session. Refactors only when the
// constrained set changes, shows a restored pose at once, drops overtaken builds, reports a
// refused system, converges on its own thread, and keeps every edit when the local step fails.
#include <chrono>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/lost_device_step.hpp"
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
  EXPECT_EQ(driver.status(), "no constraints yet");

  driver.setConstraints(f.bend(0.2));
  EXPECT_TRUE(driver.rebuilding());
  driver.poll(true);
  EXPECT_FALSE(driver.rebuilding());
  EXPECT_TRUE(driver.following());
  EXPECT_EQ(driver.builds(), 1);
  EXPECT_GT(driver.converge(1e-9).iterations, 0);
  EXPECT_TRUE(driver.converged());

  driver.setConstraints(f.bend(0.3));  // targets only
  EXPECT_FALSE(driver.rebuilding());
  EXPECT_TRUE(driver.following());
  driver.converge(1e-9);
  EXPECT_EQ(driver.builds(), 1);
  const auto handle = f.bend(0.3).handles[0].vertices[0];
  EXPECT_NEAR(driver.positions()(handle, 1), f.model.rest.positions(handle, 1) + 0.3, 1e-12);

  // A new constrained set: rebuilding until the new factor is in.
  driver.setConstraints(f.bend(0.3, -0.5));
  EXPECT_TRUE(driver.rebuilding());
  EXPECT_FALSE(driver.following());
  driver.poll(true);
  EXPECT_EQ(driver.builds(), 2);
  EXPECT_TRUE(driver.following());
}

TEST(SolverDriver, ARestoredPoseShowsAtOnceAndIsKept) {
  // As an undo does: back to earlier constraints and the pose solved under them.
  Fixture f;
  SolverDriver driver(f.model, *f.local);
  driver.setConstraints(f.bend(0.2, -0.5));
  driver.converge(1e-10);
  const arap::Positions pose = driver.positions();
  driver.setConstraints(f.bend(0.2));
  driver.converge(1e-10);
  ASSERT_NE(driver.positions(), pose);
  driver.setConstraints(f.bend(0.2, -0.5));
  driver.restorePose(pose);
  EXPECT_EQ(driver.positions(), pose);  // before the worker has even seen it
  driver.poll(true);
  driver.converge(1e-10);
  // Already converged for these constraints: the session barely moves it.
  EXPECT_LT((driver.positions() - pose).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(SolverDriver, ABuildOvertakenByAnotherEditIsDropped) {
  Fixture f;
  SolverDriver driver(f.model, *f.local);
  driver.setConstraints(f.bend(0.2));
  driver.poll(true);
  driver.setConstraints(f.bend(0.2, -0.5));  // a new set...
  driver.setConstraints(f.bend(0.25));       // ...then back to the installed one
  driver.converge(1e-9);
  EXPECT_EQ(driver.builds(), 1);  // the stale build, if started, was not installed
  EXPECT_TRUE(driver.following());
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
  EXPECT_NE(driver.status().find("no free vertex"), std::string::npos) << driver.status();
}

TEST(SolverDriver, UpdateNeverBlocksAndTheWorkerStopsWhenConverged) {
  Fixture f;
  SolverDriver driver(f.model, *f.local);
  driver.setConstraints(f.bend(0.2));
  for (int frame = 0; frame < 10000 && !driver.converged(); ++frame) driver.update();
  driver.converge(driver.tolerance());
  ASSERT_TRUE(driver.converged());
  const int iterations = driver.iterations();
  for (int frame = 0; frame < 20; ++frame) EXPECT_EQ(driver.update().iterations, 0);
  EXPECT_EQ(driver.iterations(), iterations);
}

// A local step that holds every fit at a gate while the test keeps it closed, so that the test
// knows the worker is busy.
class GatedStep final : public arap::LocalStep {
 public:
  explicit GatedStep(arap::LocalStep& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  void fit(const arap::Positions& current, const arap::FitRequest& out) override {
    {
      std::unique_lock lock(mutex_);
      ++held_;
      changed_.notify_all();
      changed_.wait(lock, [&] { return open_; });
      --held_;
    }
    inner_.fit(current, out);
  }
  void setOpen(bool open) {
    std::lock_guard lock(mutex_);
    open_ = open;
    changed_.notify_all();
  }
  /// Whether a fit is held at the gate within a minute (a guard against hanging, not a timing).
  bool waitUntilHeld() {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, std::chrono::minutes(1), [&] { return held_ > 0; });
  }

 private:
  arap::LocalStep& inner_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool open_ = true;
  int held_ = 0;
};

// The toolbox's Converge: started, it returns while the worker iterates, frames' updates keep
// returning, and the update that finds the session idle ends it and restores the tolerance.
TEST(SolverDriver, StartConvergeReturnsAndFramesKeepComingUntilItEnds) {
  Fixture f;
  GatedStep gated(*f.local);
  SolverDriver driver(f.model, gated);
  const double ownTolerance = driver.tolerance();
  driver.setConstraints(f.bend(0.2));
  driver.converge(ownTolerance);
  ASSERT_TRUE(driver.converged());

  gated.setOpen(false);
  driver.startConverge(1e-11);
  EXPECT_TRUE(driver.converging());
  EXPECT_EQ(driver.convergeTolerance(), 1e-11);
  ASSERT_TRUE(gated.waitUntilHeld());  // the worker is inside an iteration and stays there
  for (int frame = 0; frame < 5; ++frame) EXPECT_FALSE(driver.update().convergeEnded);
  EXPECT_TRUE(driver.converging());

  gated.setOpen(true);
  bool ended = false;
  for (int frame = 0; frame < 1000000 && !ended; ++frame) {
    ended = driver.update().convergeEnded;
    if (!ended) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ASSERT_TRUE(ended);
  EXPECT_FALSE(driver.converging());
  EXPECT_TRUE(driver.converged());
  EXPECT_GT(driver.iterations(), 0);  // since the converge's change of options
  EXPECT_EQ(driver.tolerance(), ownTolerance);
  EXPECT_FALSE(driver.update().convergeEnded);  // said once
}

// An edit during a converge ends it: the session's own rule applies to the new constraints.
TEST(SolverDriver, AnEditEndsAConvergeInProgress) {
  Fixture f;
  GatedStep gated(*f.local);
  SolverDriver driver(f.model, gated);
  driver.setConstraints(f.bend(0.2));
  driver.poll(true);
  gated.setOpen(false);
  driver.startConverge(1e-12);
  ASSERT_TRUE(driver.converging());
  driver.setConstraints(f.bend(0.3));
  EXPECT_FALSE(driver.converging());
  driver.startConverge(1e-12);
  driver.stopConverge();
  EXPECT_FALSE(driver.converging());
  gated.setOpen(true);
  driver.converge(driver.tolerance());
  EXPECT_TRUE(driver.converged());
  EXPECT_FALSE(driver.update().convergeEnded);
}

using arap::test::LostDeviceStep;

TEST(SolverDriver, KeepsEveryEditWhenTheLocalStepFails) {
  Fixture f;
  // The same edits on a driver whose step fails early and on one on the CPU step throughout.
  LostDeviceStep lost(f.model, 4);
  SolverDriver failing(f.model, lost);
  SolverDriver cpu(f.model, *f.local);
  arap::Positions undone = f.model.rest.positions;
  undone.col(1).array() += 0.05;
  for (SolverDriver* driver : {&failing, &cpu}) {
    driver->setConstraints(f.bend(0.2));
    driver->poll(true);
    driver->setConstraints(f.bend(0.3));  // a drag, taken in while the device fails
    driver->restorePose(undone);          // an undo
    driver->setConstraints(f.bend(0.25, -0.5));
    driver->setAcceleration(arap::Acceleration::None);
    driver->converge(1e-10);
  }
  const std::string message = "GPU local step failed (device lost); continuing on the CPU";
  EXPECT_EQ(failing.fallback(), message);
  EXPECT_TRUE(cpu.fallback().empty());
  EXPECT_TRUE(failing.converged());
  EXPECT_EQ(failing.builds(), 2);
  const auto handle = f.bend(0.25).handles[0].vertices[0];
  EXPECT_NEAR(failing.positions()(handle, 1), f.model.rest.positions(handle, 1) + 0.25, 1e-12);
  const arap::Positions& a = failing.positions();
  const arap::Positions& b = cpu.positions();
  EXPECT_LT(std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b), 1e-9);
  // The status line hears of it once.
  EXPECT_EQ(failing.update().notice, message);
  EXPECT_TRUE(failing.update().notice.empty());
  EXPECT_TRUE(cpu.update().notice.empty());
  // And edits after it go on as before, on the CPU step.
  failing.setConstraints(f.bend(0.1, -0.5));
  failing.converge(1e-10);
  EXPECT_NEAR(failing.positions()(handle, 1), f.model.rest.positions(handle, 1) + 0.1, 1e-12);
  EXPECT_TRUE(failing.update().notice.empty());
}

}  // namespace
}  // namespace engine::ui

// The asynchronous solving session: it reaches what a synchronous run reaches, takes changes
// while it factors or iterates, stops when converged and resumes on a change.
#include "arap/session.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/lost_device_step.hpp"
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

  arap::Positions synchronous(const arap::Constraints& c, int iterations = 100000,
                              std::optional<double> tolerance = std::nullopt) {
    arap::Deformer d(model, *syncStep);
    EXPECT_TRUE(d.setConstraints(c).ok());
    d.run(iterations, tolerance);
    EXPECT_TRUE(d.converged());
    return d.positions();
  }
};

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b);
}

using arap::test::LostDeviceStep;

constexpr const char* kFallbackMessage =
    "GPU local step failed (device lost); continuing on the CPU";

// Tighter than the default and far under the float round-off the failed step came with, so
// that a session still stopping by that round-off would fail the comparisons below.
constexpr double kTightTolerance = 1e-10;
arap::SessionOptions tight() {
  arap::SessionOptions options;
  options.deformer.tolerance = kTightTolerance;
  return options;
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

#ifdef __linux__
// Nice values of this process's threads, from /proc (field 19 of each task's stat).
std::vector<int> threadNiceValues() {
  std::vector<int> out;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream in(task.path() / "stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::istringstream fields(stat.substr(stat.rfind(')') + 2));  // after "(comm) "
    std::string field;
    for (int k = 3; k <= 19 && fields >> field; ++k)
      if (k == 19) out.push_back(std::stoi(field));
  }
  return out;
}

// A background session (the editor's) solves behind the renderer: its worker and the local
// step's pool run at nice 10, and it still solves to the same result.
TEST(Session, BackgroundSessionRunsItsThreadsAtLowerPriority) {
  Fixture f;
  const auto before = threadNiceValues();
  const auto lowered = [](const std::vector<int>& v) {
    return std::count_if(v.begin(), v.end(), [](int n) { return n >= 10; });
  };
  arap::SessionOptions options;
  options.background = true;
  arap::Session session(f.model, *f.sessionStep, options);
  session.setConstraints(f.bend.constraints);
  const auto done = session.wait();
  ASSERT_TRUE(done.error.empty()) << done.error;
  const auto after = threadNiceValues();
  // The session's worker, and the pool's workers where there is more than one core.
  const long expected = std::thread::hardware_concurrency() > 1 ? 2 : 1;
  EXPECT_GE(lowered(after) - lowered(before), expected);
  EXPECT_EQ(*done.positions, f.synchronous(f.bend.constraints));
}
#endif

// The session builds its systems within SessionOptions::solverOptions: a budget of one thread
// factors L_ff whole, a budget of four cuts it (partitioning lowered to this small tube), and
// both give the same pose.
TEST(Session, FactorsWithinItsThreadBudget) {
  Fixture f;
  auto solve = [&](unsigned threads) {
    arap::SessionOptions options = tight();
    options.solverOptions = {.threads = threads, .cutFrom = 500, .leafSupernodalFrom = 1u << 30};
    arap::Session session(f.model, *f.sessionStep, options);
    session.setConstraints(f.bend.constraints);
    auto done = session.wait();
    EXPECT_TRUE(done.error.empty()) << done.error;
    return done;
  };
  const auto whole = solve(1), cut = solve(4);
  ASSERT_TRUE(whole.system && cut.system);
  EXPECT_EQ(whole.system->partitions(), 1u) << whole.system->solverName();
  EXPECT_GT(cut.system->partitions(), 1u) << cut.system->solverName();
  EXPECT_LT(rmsOverDiagonal(*whole.positions, *cut.positions), 1e-8);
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
  // As soon as the stopping rule may judge at all (see convergence.hpp): no run stops sooner.
  EXPECT_EQ(third.iterations, 10);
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

// waitUntilTaken returns once a change has been acted on, while the worker goes on iterating
// (wait() would block until convergence, here never), and once a new constrained set is built.
TEST(Session, WaitUntilTakenReturnsWhileTheWorkerIterates) {
  Fixture f;
  arap::SessionOptions options;
  options.deformer.tolerance = 0;  // never converged: busy until the limit
  options.maxIterations = 1000000;
  arap::Session session(f.model, *f.sessionStep, options);
  const std::uint64_t first = session.setConstraints(f.bend.constraints);
  const auto built = session.waitUntilTaken(first);
  EXPECT_GE(built.change, first);
  EXPECT_FALSE(built.factoring);
  ASSERT_TRUE(built.system);
  EXPECT_GE(built.iterations, 1);
  EXPECT_FALSE(built.idle);
  auto moved = f.bend.constraints;
  moved.handles[0].transform.translate *= 0.5;
  const std::uint64_t second = session.setConstraints(moved);
  EXPECT_GT(second, first);
  const auto retargeted = session.waitUntilTaken(second);
  EXPECT_GE(retargeted.change, second);
  EXPECT_FALSE(retargeted.idle);
  EXPECT_LT(retargeted.iterations, 1000000);
  // A handle vertex is at its new target in the published pose.
  const std::uint32_t v = moved.handles[0].vertices[0];
  arap::Positions targets = f.model.rest.positions;
  moved.applyTargets(f.model.rest.positions, targets);
  EXPECT_LT((retargeted.positions->row(v) - targets.row(v)).norm(), 1e-12);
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

TEST(Session, AFailingLocalStepIsReplacedByTheCpuOneOnce) {
  Fixture f;
  LostDeviceStep lost(f.model, 5);
  arap::Session session(f.model, lost, tight());
  EXPECT_TRUE(session.latest().fallback.empty());
  EXPECT_EQ(session.latest().localStep, "gpu (test device)");
  session.setConstraints(f.bend.constraints);
  const auto done = session.wait();
  ASSERT_TRUE(done.error.empty()) << done.error;
  EXPECT_EQ(done.fallback, kFallbackMessage);
  EXPECT_EQ(done.localStep, "cpu");
  EXPECT_TRUE(done.converged);
  EXPECT_GT(done.iterations, 3);  // the iterations before the failure count
  // The failed step is never asked again, and the CPU's stopping rule (not the float one the
  // session started with) decides convergence: the result is the CPU run's.
  EXPECT_EQ(lost.failures, 1);
  EXPECT_EQ(lost.fits, 6);
  // Both runs stop within the tolerance of the solution (an estimate), so within a few of each
  // other.
  const double tolerance = 10 * kTightTolerance;
  EXPECT_LT(
      rmsOverDiagonal(*done.positions, f.synchronous(f.bend.constraints, 100000, kTightTolerance)),
      tolerance);

  // Later edits run on the CPU step; the message stays the one it was.
  auto moved = f.bend.constraints;
  moved.handles[0].transform.degrees = 70;
  session.setConstraints(moved);
  const auto second = session.wait();
  EXPECT_TRUE(second.converged);
  EXPECT_EQ(second.fallback, kFallbackMessage);
  EXPECT_EQ(lost.failures, 1);
  EXPECT_EQ(session.builds(), 1);
  EXPECT_LT(rmsOverDiagonal(*second.positions, f.synchronous(moved, 100000, kTightTolerance)),
            tolerance);
}

TEST(Session, AFailureAfterAnEditKeepsThePoseAndTheTargets) {
  Fixture f;
  // Converged on the first constraints with the failing step still working...
  LostDeviceStep lost(f.model, 1000000);
  arap::Session session(f.model, lost, tight());
  session.setConstraints(f.bend.constraints);
  const auto first = session.wait();
  ASSERT_TRUE(first.converged);
  ASSERT_TRUE(first.fallback.empty());
  // ...then an undo to a pose and new targets, the device lost two fits into them.
  lost.fits = 1000000 - 2;
  auto moved = f.bend.constraints;
  moved.handles[0].transform.translate *= 0.5;
  arap::Positions pose = f.model.rest.positions;
  session.setConstraints(moved);
  session.setPose(pose);
  const auto done = session.wait();
  ASSERT_TRUE(done.error.empty()) << done.error;
  EXPECT_EQ(done.fallback, kFallbackMessage);
  EXPECT_EQ(lost.failures, 1);
  EXPECT_TRUE(done.converged);
  for (const auto& h : moved.handles)
    for (auto v : h.vertices)
      EXPECT_EQ(done.positions->row(v).transpose(),
                h.transform.apply(f.model.rest.positions.row(v).transpose()));
  EXPECT_LT(rmsOverDiagonal(*done.positions, f.synchronous(moved, 100000, kTightTolerance)),
            10 * kTightTolerance);
}

TEST(Session, WithoutAFallbackAFailingStepStopsWithAnError) {
  Fixture f;
  LostDeviceStep lost(f.model, 3);
  arap::SessionOptions options;
  options.fallbackLocalStep = nullptr;
  arap::Session session(f.model, lost, options);
  session.setConstraints(f.bend.constraints);
  auto s = session.wait();
  EXPECT_NE(s.error.find("device lost"), std::string::npos) << s.error;
  EXPECT_TRUE(s.fallback.empty());
  EXPECT_TRUE(s.idle);
  EXPECT_EQ(lost.failures, 1);

  // A fallback that fails too: the error names both failures, and nothing crashes.
  options.fallbackLocalStep = [](const arap::ArapModel& model) {
    return std::make_unique<LostDeviceStep>(model, 0);
  };
  session.setOptions(options);
  session.setConstraints(f.bend.constraints);
  s = session.wait();
  EXPECT_NE(s.error.find("device lost"), std::string::npos) << s.error;
  EXPECT_EQ(s.fallback, "GPU local step failed (device lost); continuing on gpu (test device)");
  EXPECT_FALSE(s.converged);
}

// A step with a float step's noise: the CPU step's right-hand side with a relative error of
// about 1e-7 on every entry, varying from fit to fit, and float's precision.
class NoisyStep final : public arap::LocalStep {
 public:
  explicit NoisyStep(const arap::ArapModel& model) : inner_(arap::makeCpuLocalStep(model)) {}
  std::string name() const override { return "gpu (noisy test device)"; }
  double precision() const override { return std::numeric_limits<float>::epsilon(); }
  void fit(const arap::Positions& current, const arap::FitRequest& out) override {
    inner_->fit(current, out);
    ++fits;
    if (!out.rhs) return;
    std::uint32_t state = 2654435761u * static_cast<std::uint32_t>(fits.load());
    for (Eigen::Index k = 0; k < out.rhs->size(); ++k) {
      state = state * 1664525u + 1013904223u;
      const double unit = static_cast<double>(state >> 8) / 16777216.0 - 0.5;  // [−½, ½)
      out.rhs->data()[k] *= 1 + 2e-7 * unit;
    }
  }
  std::atomic<int> fits = 0;

 private:
  std::unique_ptr<arap::LocalStep> inner_;
};

// A float step cannot settle closer than its noise; the session finishes such a solve on the
// CPU step in double, so the result is the CPU's to the tolerance, and it goes back to the
// caller's step at the next change.
TEST(Session, AFloatStepIsFinishedInDoubleOnTheCpu) {
  Fixture f;
  NoisyStep noisy(f.model);
  arap::Session session(f.model, noisy);
  session.setConstraints(f.bend.constraints);
  const auto done = session.wait(120s);
  ASSERT_TRUE(done.error.empty()) << done.error;
  ASSERT_TRUE(done.converged);
  EXPECT_NE(done.polish.find("GPU local step reached its round-off after"), std::string::npos)
      << done.polish;
  EXPECT_NE(done.polish.find("finished on the CPU in double precision"), std::string::npos);
  EXPECT_TRUE(done.fallback.empty());
  EXPECT_EQ(done.localStep, "cpu");
  const arap::Positions exact = f.synchronous(f.bend.constraints, 100000, 1e-12);
  EXPECT_LT(rmsOverDiagonal(*done.positions, exact), 3 * arap::kDefaultTolerance);

  // The next change is the caller's step's again, and it is finished the same way.
  const int fitsBefore = noisy.fits;
  auto moved = f.bend.constraints;
  moved.handles[0].transform.degrees = 60;
  session.setConstraints(moved);
  const auto second = session.wait(120s);
  ASSERT_TRUE(second.converged);
  EXPECT_GT(noisy.fits, fitsBefore + 3);
  EXPECT_FALSE(second.polish.empty());
  EXPECT_LT(rmsOverDiagonal(*second.positions, f.synchronous(moved, 100000, 1e-12)),
            3 * arap::kDefaultTolerance);
}

}  // namespace

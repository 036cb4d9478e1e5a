// A soak of the solving session: 10,000 seeded random edits (constraint sets, target moves,
// refused constraints, pose resets, undo and redo as returns to earlier states, option changes)
// arrive while the worker factors and iterates, on a local step that fails partway through as a
// lost device would. After every edit the published ids never go backwards; after every batch
// the pose is finite; every few hundred edits the session is left to settle, and then its pose
// is a synchronous Deformer's for the same constraints and targets.
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/scenario.hpp"
#include "arap/session.hpp"

namespace {

constexpr int kEdits = 10000;
constexpr int kBatch = 50;         // edits between checks of the published pose
constexpr int kSettleEvery = 250;  // edits between waits for convergence
constexpr double kTolerance = 1e-9;

// The CPU step until the test says the device is lost; from then on every fit throws.
class FailingStep final : public arap::LocalStep {
 public:
  explicit FailingStep(const arap::ArapModel& model) : inner_(arap::makeCpuLocalStep(model)) {}
  std::string name() const override { return "gpu (soak device)"; }
  void fit(const arap::Positions& current, const arap::FitRequest& out) override {
    if (lost) throw std::runtime_error("device lost");
    inner_->fit(current, out);
  }
  std::atomic<bool> lost = false;

 private:
  std::unique_ptr<arap::LocalStep> inner_;
};

// What an editor's undo stack holds: the constraints and the pose shown with them.
struct State {
  arap::Constraints constraints;
  std::shared_ptr<const arap::Positions> pose;
};

class Soak {
 public:
  explicit Soak(std::uint64_t seed) : rng_(seed) {
    const auto& p = model_.rest.positions;
    for (Eigen::Index v = 0; v < p.rows(); ++v) x_.push_back(p(v, 0));
  }

  const arap::ArapModel& model() const { return model_; }

  double uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  int pick(int n) { return std::uniform_int_distribution<>(0, n - 1)(rng_); }

  /// Vertices with x in [lo, hi] (the tube runs from x = −1 to 1).
  std::vector<std::uint32_t> slab(double lo, double hi) const {
    std::vector<std::uint32_t> out;
    for (std::size_t v = 0; v < x_.size(); ++v)
      if (x_[v] >= lo && x_[v] <= hi) out.push_back(std::uint32_t(v));
    return out;
  }

  arap::RigidTransform randomTransform(const arap::HandleGroup& group) {
    arap::RigidTransform t;
    t.translate = {uniform(-0.3, 0.3), uniform(-0.3, 0.3), uniform(-0.3, 0.3)};
    t.axis = {uniform(-1, 1), uniform(-1, 1), uniform(0.1, 1)};
    t.degrees = uniform(-50, 50);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (auto v : group.vertices) centroid += model_.rest.positions.row(v).transpose();
    t.pivot = centroid / double(group.vertices.size());
    return t;
  }

  /// A new constrained set: one or two rings fixed on the left, the right end a handle, and
  /// sometimes a second handle in the middle.
  arap::Constraints randomConstraints() {
    arap::Constraints c;
    c.fixed = slab(-1.0, -1.0 + 0.17 * (1 + pick(2)));
    arap::HandleGroup right;
    right.vertices = slab(1.0 - 0.17 * (1 + pick(2)), 1.0);
    right.transform = randomTransform(right);
    c.handles.push_back(right);
    if (pick(3) == 0) {
      arap::HandleGroup middle;
      middle.vertices = slab(-0.1, 0.1);
      middle.transform = randomTransform(middle);
      middle.transform.degrees *= 0.3;
      c.handles.push_back(middle);
    }
    return c;
  }

  /// Refused on purpose: a vertex out of range, nothing constrained, or nothing free.
  arap::Constraints badConstraints() {
    arap::Constraints c;
    switch (pick(3)) {
      case 0:
        c = randomConstraints();
        c.fixed.push_back(std::uint32_t(x_.size() + pick(100)));
        break;
      case 1:
        break;
      default:
        c.fixed = slab(-2, 2);
    }
    return c;
  }

  arap::SessionOptions randomOptions() {
    arap::SessionOptions o;
    const double tolerances[] = {1e-4, 1e-6, 1e-8, 1e-10, 0};
    o.deformer.tolerance = tolerances[pick(5)];
    o.deformer.acceleration = pick(2) ? arap::Acceleration::Anderson : arap::Acceleration::None;
    o.deformer.window = 1 + pick(8);
    const int limits[] = {0, 0, 3, 40};
    o.maxIterations = limits[pick(4)];
    if (o.deformer.tolerance == 0 && o.maxIterations == 0) o.maxIterations = 20;
    return o;
  }

  /// A converged synchronous run for `c`, from the rest pose.
  arap::Positions synchronous(const arap::Constraints& c) {
    arap::Deformer d(model_, *syncStep_, {.tolerance = kTolerance});
    EXPECT_TRUE(d.setConstraints(c).ok());
    d.run(100000);
    EXPECT_TRUE(d.converged());
    return d.positions();
  }

  std::mt19937_64 rng_;

 private:
  arap::ArapModel model_ = arap::buildModel(arap::makeTube(10, 6), arap::WeightType::CotanClamped,
                                            arap::EnergyType::Spokes);
  std::unique_ptr<arap::LocalStep> syncStep_ = arap::makeCpuLocalStep(model_);
  std::vector<double> x_;
};

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b);
}

TEST(SessionSoak, TenThousandRandomEdits) {
  Soak soak(20241217);
  const arap::ArapModel& model = soak.model();
  const auto n = Eigen::Index(model.rest.vertexCount());
  FailingStep step(model);
  const int loseDeviceAt = 2000 + soak.pick(6000);
  arap::SessionOptions standard;
  standard.deformer.tolerance = kTolerance;
  arap::Session session(model, step, standard);

  State current{soak.randomConstraints(), nullptr};
  std::vector<State> undo, redo;
  std::uint64_t lastChange = session.setConstraints(current.constraints);
  std::uint64_t seenVersion = 0, seenChange = 0;
  int settles = 0;

  const auto remember = [&] {
    current.pose = session.latest().positions;
    undo.push_back(current);
    if (undo.size() > 64) undo.erase(undo.begin());
    redo.clear();
  };

  for (int edit = 1; edit <= kEdits; ++edit) {
    SCOPED_TRACE("edit " + std::to_string(edit));
    if (edit == loseDeviceAt) step.lost = true;  // taken over by the next fit
    const int kind = soak.pick(100);
    if (kind < 30) {  // a drag: the targets of one handle
      remember();
      auto& group = current.constraints.handles[soak.pick(int(current.constraints.handles.size()))];
      group.transform = soak.randomTransform(group);
      lastChange = session.setConstraints(current.constraints);
    } else if (kind < 40) {  // a new region or handle
      remember();
      current.constraints = soak.randomConstraints();
      lastChange = session.setConstraints(current.constraints);
    } else if (kind < 44) {  // refused; the next constraint edit brings back `current`
      lastChange = session.setConstraints(soak.badConstraints());
    } else if (kind < 52) {
      lastChange = session.resetPose();
    } else if (kind < 56) {  // a pose near the rest pose, as a loaded one
      arap::Positions pose = model.rest.positions;
      for (Eigen::Index v = 0; v < n; ++v)
        pose.row(v) += Eigen::RowVector3d(soak.uniform(-0.03, 0.03), soak.uniform(-0.03, 0.03),
                                          soak.uniform(-0.03, 0.03));
      lastChange = session.setPose(pose);
    } else if (kind < 72) {  // undo: back to earlier constraints and the pose shown with them
      if (!undo.empty()) {
        current.pose = session.latest().positions;
        redo.push_back(current);
        current = undo.back();
        undo.pop_back();
        session.setConstraints(current.constraints);
        lastChange = session.setPose(*current.pose);
      }
    } else if (kind < 80) {  // redo
      if (!redo.empty()) {
        current.pose = session.latest().positions;
        undo.push_back(current);
        current = redo.back();
        redo.pop_back();
        session.setConstraints(current.constraints);
        lastChange = session.setPose(*current.pose);
      }
    } else if (kind < 90) {
      lastChange = session.setOptions(soak.randomOptions());
    } else {  // readers beside the edits
      EXPECT_LE(session.builds(), edit + 1);
      EXPECT_LE(session.history().size(), 100000u);
    }
    // Let the worker take in some of the edits one by one, and others in a burst.
    if (soak.pick(4) == 0) std::this_thread::sleep_for(std::chrono::microseconds(soak.pick(200)));

    const arap::SessionSnapshot s = session.latest();
    ASSERT_GE(s.version, seenVersion);
    ASSERT_GE(s.change, seenChange);
    ASSERT_LE(s.change, lastChange);
    seenVersion = s.version;
    seenChange = s.change;

    if (edit % kBatch == 0) {
      ASSERT_TRUE(s.positions);
      ASSERT_EQ(s.positions->rows(), n);
      ASSERT_TRUE(s.positions->allFinite());
      if (s.error.empty()) {
        ASSERT_TRUE(std::isfinite(s.energy));
      }
    }
    if (edit % kSettleEvery == 0) {
      // The session's own rule again and the current (valid) constraints, then wait.
      session.setOptions(standard);
      lastChange = session.setConstraints(current.constraints);
      const auto settled = session.wait(std::chrono::seconds(60));
      ASSERT_TRUE(settled.idle) << "not settled within 60 s";
      ASSERT_EQ(settled.change, lastChange);
      ASSERT_TRUE(settled.error.empty()) << settled.error;
      ASSERT_TRUE(settled.converged);
      ASSERT_GE(settled.version, seenVersion);
      seenVersion = settled.version;
      seenChange = settled.change;
      EXPECT_EQ(session.history().size(), std::size_t(settled.iterations));
      for (const auto& h : current.constraints.handles)
        for (auto v : h.vertices)
          ASSERT_EQ(settled.positions->row(v).transpose(),
                    h.transform.apply(model.rest.positions.row(v).transpose()));
      for (auto v : current.constraints.fixed)  // never in a handle here
        ASSERT_EQ(settled.positions->row(v), model.rest.positions.row(v));
      EXPECT_LT(rmsOverDiagonal(*settled.positions, soak.synchronous(current.constraints)),
                10 * kTolerance);
      ++settles;
    }
  }
  EXPECT_EQ(settles, kEdits / kSettleEvery);
  // The step failed partway through and the CPU step took over.
  EXPECT_EQ(session.latest().fallback,
            "GPU local step failed (device lost); continuing on the CPU");
}

}  // namespace

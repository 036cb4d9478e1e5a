#pragma once
// Keeps the Deformer following the editing state. Moving targets only updates right-hand
// sides; a change of the constrained set builds a new System on a worker thread while the old
// one keeps serving, and the new one is installed by poll() once it is ready.
#include <cstdint>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/deformer.hpp"
#include "arap/model.hpp"
#include "arap/system.hpp"

namespace engine::ui {

struct StepStats {
  int iterations = 0;
  double localMs = 0;
  double solveMs = 0;
  double energy = 0;
};

class SolverDriver {
 public:
  /// `model` and `local` must outlive the driver.
  SolverDriver(const arap::ArapModel& model, arap::LocalStep& local);
  ~SolverDriver();
  SolverDriver(const SolverDriver&) = delete;
  SolverDriver& operator=(const SolverDriver&) = delete;

  /// The constraints to follow from now on.
  void setConstraints(const arap::Constraints& constraints);
  /// Puts back a pose (#V by 3), e.g. on undo; applied again when a pending system arrives.
  void restorePose(const arap::Positions& pose);
  void resetPose();
  /// Installs a finished system; with `wait`, blocks for the one being built (replay mode).
  void poll(bool wait);
  /// Up to `iterations` local/global iterations (none while no system fits the constraints);
  /// stops early when the relative energy change is at most `tolerance` (> 0).
  StepStats step(int iterations, double tolerance = 0);

  const arap::Positions& positions() const { return deformer_.positions(); }
  bool rebuilding() const { return pending_.valid(); }
  /// The solver follows the current constraints (a system for their constrained set is in).
  bool following() const { return following_; }
  /// Why nothing is solved (empty when following or rebuilding).
  const std::string& status() const { return status_; }
  const arap::System* system() const { return deformer_.system().get(); }
  double energy();
  /// Counts how many systems were installed (for the panel and tests).
  int builds() const { return builds_; }

 private:
  void startBuild(const arap::Constraints& constraints, std::vector<std::uint8_t> mask);

  const arap::ArapModel& model_;
  arap::Deformer deformer_;
  arap::Constraints wanted_;
  std::vector<std::uint8_t> wantedMask_;
  std::vector<std::uint8_t> installedMask_;  // the deformer's system's constrained set
  std::future<arap::Result<std::shared_ptr<const arap::System>>> pending_;
  arap::Constraints pendingConstraints_;
  std::vector<std::uint8_t> pendingMask_;
  std::optional<arap::Positions> pendingPose_;
  bool following_ = false;
  std::string status_ = "no constraints yet";
  int builds_ = 0;
};

}  // namespace engine::ui

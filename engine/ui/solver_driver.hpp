#pragma once
// Keeps the editor's solve following the editing state, through the library's solving session
// (arap::Session): the solve runs on the session's worker thread, so a frame never waits for a
// factorization or an iteration. The driver turns the session's snapshots into what a frame
// draws and the panels show, and keeps the editor's view consistent right after an edit (a
// restored pose shows at once, not when the worker gets to it).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/model.hpp"
#include "arap/session.hpp"
#include "arap/system.hpp"

namespace engine::ui {

struct StepStats {
  int iterations = 0;  // iterations the worker finished since the last update()
  double localMs = 0;  // of the last of them
  double solveMs = 0;
  double energy = 0;
  /// Said once, by the first update() after the local step failed and the CPU one took over
  /// (see arap::SessionSnapshot::fallback): for the status line. Empty otherwise.
  std::string notice;
  /// The update() on which a converge begun by startConverge() ended (the session idle again).
  bool convergeEnded = false;
};

class SolverDriver {
 public:
  /// `model` and `local` must outlive the driver; `local` is used on the session's thread.
  SolverDriver(const arap::ArapModel& model, arap::LocalStep& local,
               arap::SessionOptions options = {});
  ~SolverDriver();
  SolverDriver(const SolverDriver&) = delete;
  SolverDriver& operator=(const SolverDriver&) = delete;

  /// The constraints to follow from now on.
  void setConstraints(const arap::Constraints& constraints);
  /// Puts back a pose (#V by 3), e.g. on undo; positions() shows it at once.
  void restorePose(const arap::Positions& pose);
  void resetPose();
  /// Takes in the session's latest snapshot. With `wait` (scripted replays), first waits until
  /// the session has taken in the last change of the constrained set and of the pose, and has
  /// a factor for the current constraints: one iteration after such a change, never for new
  /// targets alone (a drag).
  void poll(bool wait);
  /// A frame's update: poll(false), then what the worker did since the last update.
  StepStats update();
  /// Blocks until the session has converged under `tolerance` (or stopped after
  /// `maxIterations` since the last change, when > 0), then goes back to the session's own
  /// tolerance. For the toolbox's Converge button and the `converge` replay event.
  StepStats converge(double tolerance, int maxIterations = 0);
  /// The same without waiting, for the toolbox's Converge button: the session converges on its
  /// own thread while frames keep coming, and the update() that finds it idle under the new
  /// rule ends it (StepStats::convergeEnded) and goes back to the session's own tolerance. An
  /// edit (constraints, a pose), a new tolerance or acceleration, or stopConverge() ends it
  /// early.
  void startConverge(double tolerance, int maxIterations = 0);
  void stopConverge();
  /// A converge begun by startConverge() is running.
  bool converging() const { return converging_; }
  /// Its tolerance while it runs.
  double convergeTolerance() const { return convergeTolerance_; }
  /// The latest iteration's residual (RMS ‖G(x) − x‖ over the bounding-box diagonal), which
  /// the stopping rule compares with the tolerance.
  double residual() const { return snapshot_.last.residual; }
  /// The stopping rule's tolerance for the solve (see arap/convergence.hpp).
  void setTolerance(double tolerance);
  double tolerance() const { return options_.deformer.tolerance; }
  void setAcceleration(arap::Acceleration acceleration);
  arap::Acceleration acceleration() const { return options_.deformer.acceleration; }

  const arap::Positions& positions() const { return *pose_; }
  bool rebuilding() const;
  /// The solver follows the current constraints (a system for their constrained set is in).
  bool following() const;
  /// Converged under the stopping rule for the current constraints.
  bool converged() const { return following() && snapshot_.converged; }
  /// Iterations since the last change.
  int iterations() const { return snapshot_.iterations; }
  /// Why nothing is solved (empty when following or rebuilding).
  std::string status() const;
  const arap::System* system() const { return snapshot_.system.get(); }
  double energy() const { return snapshot_.energy; }
  /// How many systems the session built (for the panel and tests).
  int builds() const { return session_->builds(); }
  /// Why the session left its local step for the CPU one; empty while it has not.
  const std::string& fallback() const { return snapshot_.fallback; }

 private:
  const arap::ArapModel& model_;
  arap::SessionOptions options_;
  std::unique_ptr<arap::Session> session_;
  arap::SessionSnapshot snapshot_;
  std::shared_ptr<const arap::Positions> pose_;  // what positions() shows
  std::vector<std::uint8_t> wantedMask_;
  arap::Constraints wanted_;
  bool anyConstraint_ = false;
  bool maskChanging_ = false;      // a new constrained set the session has not taken in yet
  std::uint64_t maskChange_ = 0;   // the session's number of our last change of the constrained set
  std::uint64_t poseChange_ = 0;   // ... of our last restorePose or resetPose
  std::uint64_t lastVersion_ = 0;  // snapshot version of the last update()
  bool fallbackSaid_ = false;      // an update() has returned the fallback's notice
  bool converging_ = false;        // startConverge() is running
  std::uint64_t convergeChange_ = 0;  // the session's number of its options change
  double convergeTolerance_ = 0;
};

}  // namespace engine::ui

#pragma once
// An asynchronous ARAP solve: a Deformer driven by a worker thread of its own, so that its
// caller (the editor's frame loop, or `arap deform`) never waits for a factorization or an
// iteration.
//
// Changes arrive at any moment: new constraints (a new system is factored on the worker when
// the constrained set changed; a build overtaken by a later change of the set is dropped
// instead of installed), new targets (right-hand sides only), a pose to start from (undo),
// options. The worker iterates from the current pose until the stopping rule of
// convergence.hpp says converged (or an iteration limit is reached), then sleeps until the next
// change. After every iteration it publishes a snapshot (positions, energy, counts) that
// latest() returns without waiting for the worker.
//
// A local step that throws (a GPU device lost mid-run) is replaced once by the one
// SessionOptions::fallbackLocalStep makes (the CPU step by default): the fit that failed is
// done again by the replacement, so the pose, constraints and targets stay as they were, and
// the solve goes on from there. SessionSnapshot::fallback says so from then on. The same
// step finishes a solve that a float step (the GPU's) has brought to its round-off before the
// tolerance (SessionSnapshot::polish), until the next change.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "arap/deformer.hpp"

namespace arap {

struct SessionOptions {
  DeformerOptions deformer;
  SolverKind solver = SolverKind::Auto;
  /// The factorizations' thread budget and thresholds (for the systems the session builds).
  SolverOptions solverOptions;
  /// Iterations after each change before the worker stops even if not converged; 0: no limit.
  int maxIterations = 0;
  /// Makes the local step that takes over when the session's own throws from fit() (once per
  /// session). Empty: a throwing local step stops the solve with an error instead.
  std::function<std::unique_ptr<LocalStep>(const ArapModel&)> fallbackLocalStep = makeCpuLocalStep;
  /// Solve behind the process's other threads: the worker and the local step's threads run at
  /// nice +10 (Linux), so a renderer sharing the cores is served first and the solver takes
  /// what is left. For the editor; read when the session starts, and it stays so for the rest
  /// of the process.
  bool background = false;
};

/// What the worker last published. Cheap to copy: the pose is shared, never modified.
struct SessionSnapshot {
  std::shared_ptr<const Positions> positions;  // #V by 3; the rest pose before any iteration
  std::uint64_t version = 0;                   // increases with every published pose
  std::uint64_t change = 0;  // the last change the worker has taken in (see Session::change)
  int iterations = 0;        // since that change
  double energy = 0;         // of `positions`
  IterationStats last;       // the last iteration's figures
  bool converged = false;    // the stopping rule holds for `positions`
  bool idle = false;         // the worker has nothing left to do until the next change
  bool factoring = false;    // a system for new constraints is being built
  std::shared_ptr<const System> system;  // the installed system (null before the first)
  std::string error;  // why the current constraints cannot be solved; empty when they can
  /// Set once the local step failed and the fallback took over: "GPU local step failed
  /// (<what>); continuing on the CPU". Empty before; never changes after.
  std::string fallback;
  /// Set while the solve since the last change is being finished in double on the fallback's
  /// step because the caller's (float) step reached its round-off before the tolerance (see
  /// ConvergenceMonitor::needsPrecision): "GPU local step reached its round-off after N
  /// iterations; finished on the CPU in double precision". The caller's step takes over again
  /// at the next change.
  std::string polish;
  std::string localStep;  // LocalStep::name() of the step in use
};

class Session {
 public:
  /// `model` and `local` must outlive the session; `local` is used by the worker thread only
  /// (and no more once the fallback has taken over from it).
  Session(const ArapModel& model, LocalStep& local, SessionOptions options = {});
  ~Session();  // stops the worker (after its current iteration or build)
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// The constraints to follow from now on. When `system` is given it must have been built for
  /// these constraints' constrained set, and is installed instead of building one.
  /// Returns the change's number (compare with SessionSnapshot::change).
  std::uint64_t setConstraints(const Constraints& constraints,
                               std::shared_ptr<const System> system = {});
  /// Continue from this pose (#V by 3; targets are pasted in), e.g. after an undo.
  std::uint64_t setPose(const Positions& pose);
  std::uint64_t resetPose();
  std::uint64_t setOptions(const SessionOptions& options);

  /// The latest snapshot; never waits for an iteration or a build.
  SessionSnapshot latest() const;
  /// Waits until the worker is idle (converged, at its iteration limit, or refused) having
  /// taken in every change made so far, or until `timeout` passes; returns the latest snapshot.
  SessionSnapshot wait(std::optional<std::chrono::milliseconds> timeout = std::nullopt) const;
  /// Waits until the worker has published a snapshot that took in change `change` (a number
  /// setConstraints, setPose, resetPose or setOptions returned) and is not building a system,
  /// however busy it stays after that; returns that snapshot. For a caller that must see each
  /// change acted on (the editor's replays), without waiting for convergence as wait() does.
  SessionSnapshot waitUntilTaken(std::uint64_t change) const;
  /// Every iteration's figures since the last change (for reports).
  std::vector<IterationStats> history() const;
  /// The number of systems the worker has built and installed (not counting those handed in,
  /// nor builds dropped because a later change overtook them).
  int builds() const;

 private:
  struct Pending;
  class Takeover;
  void run();

  const ArapModel& model_;
  // Touched by the worker only (and the constructor). The deformer runs on `local_`, which
  // forwards to the caller's step until it fails, then to the fallback; the deformer is made
  // again then, for the fallback's precision (see convergence.hpp).
  std::unique_ptr<Takeover> local_;
  std::unique_ptr<Deformer> deformer_;
  std::shared_ptr<const Ordering> ordering_;  // the mesh's, computed by the first build

  mutable std::mutex mutex_;
  mutable std::condition_variable wake_;  // the worker waits here for changes
  mutable std::condition_variable published_;
  std::unique_ptr<Pending> pending_;  // changes not taken in yet
  std::uint64_t changes_ = 0;         // changes made so far
  SessionSnapshot snapshot_;
  std::vector<IterationStats> history_;
  int builds_ = 0;
  bool stop_ = false;
  std::thread worker_;  // last: starts once everything above exists
};

}  // namespace arap

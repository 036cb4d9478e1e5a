#include "arap/session.hpp"

#include <cmath>
#include <exception>
#include <utility>

#include "arap/trace.hpp"

namespace arap {

struct Session::Pending {
  std::optional<Constraints> constraints;
  std::shared_ptr<const System> system;  // built by the caller for `constraints`
  std::optional<Positions> pose;
  bool resetPose = false;
  std::optional<SessionOptions> options;

  bool any() const { return constraints || pose || resetPose || options; }
};

Session::Session(const ArapModel& model, LocalStep& local, SessionOptions options)
    : model_(model),
      deformer_(model, local, options.deformer),
      pending_(std::make_unique<Pending>()) {
  snapshot_.positions = std::make_shared<const Positions>(model.rest.positions);
  snapshot_.idle = true;
  pending_->options = options;
  worker_ = std::thread([this] { run(); });
}

Session::~Session() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  worker_.join();
}

std::uint64_t Session::setConstraints(const Constraints& constraints,
                                      std::shared_ptr<const System> system) {
  std::lock_guard lock(mutex_);
  pending_->constraints = constraints;
  pending_->system = std::move(system);
  wake_.notify_all();
  return ++changes_;
}

std::uint64_t Session::setPose(const Positions& pose) {
  std::lock_guard lock(mutex_);
  pending_->pose = pose;
  pending_->resetPose = false;
  wake_.notify_all();
  return ++changes_;
}

std::uint64_t Session::resetPose() {
  std::lock_guard lock(mutex_);
  pending_->pose.reset();
  pending_->resetPose = true;
  wake_.notify_all();
  return ++changes_;
}

std::uint64_t Session::setOptions(const SessionOptions& options) {
  std::lock_guard lock(mutex_);
  pending_->options = options;
  wake_.notify_all();
  return ++changes_;
}

SessionSnapshot Session::latest() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

SessionSnapshot Session::wait(std::optional<std::chrono::milliseconds> timeout) const {
  std::unique_lock lock(mutex_);
  auto done = [&] { return snapshot_.idle && snapshot_.change == changes_; };
  if (timeout)
    published_.wait_for(lock, *timeout, done);
  else
    published_.wait(lock, done);
  return snapshot_;
}

std::vector<IterationStats> Session::history() const {
  std::lock_guard lock(mutex_);
  return history_;
}

int Session::builds() const {
  std::lock_guard lock(mutex_);
  return builds_;
}

void Session::run() {
  trace::nameThread("solver");
  const std::size_t n = model_.rest.vertexCount();
  SessionOptions options;
  Constraints wanted;
  std::vector<std::uint8_t> installedMask;
  std::string error;
  int iterations = 0;
  std::uint64_t taken = 0;
  // Published poses are shared with readers; a buffer no reader holds any more is reused, so
  // publishing costs a copy, not an allocation.
  std::vector<std::shared_ptr<Positions>> pool;

  auto publish = [&](const IterationStats* stats, bool idle, bool factoring) {
    std::shared_ptr<Positions> buffer;
    for (auto& b : pool)
      if (b.use_count() == 1) buffer = b;
    if (!buffer) buffer = pool.emplace_back(std::make_shared<Positions>());
    *buffer = deformer_.positions();
    std::lock_guard lock(mutex_);
    snapshot_.positions = buffer;
    ++snapshot_.version;
    snapshot_.change = taken;
    snapshot_.iterations = iterations;
    if (stats) {
      snapshot_.last = *stats;
      snapshot_.energy = stats->energy;
      history_.push_back(*stats);
    } else if (deformer_.system() && !factoring) {
      snapshot_.energy = deformer_.energy();
    }
    snapshot_.converged = deformer_.converged();
    snapshot_.idle = idle;
    snapshot_.factoring = factoring;
    snapshot_.system = deformer_.system();
    snapshot_.error = error;
    published_.notify_all();
  };

  for (;;) {
    Pending change;
    {
      std::unique_lock lock(mutex_);
      const bool busy = deformer_.system() && error.empty() && !deformer_.converged() &&
                        (options.maxIterations <= 0 || iterations < options.maxIterations);
      wake_.wait(lock, [&] { return stop_ || pending_->any() || busy; });
      if (stop_) return;
      change = std::move(*pending_);
      *pending_ = Pending{};
      taken = changes_;
    }
    try {
      bool changed = false;
      if (change.options) {
        options = *change.options;
        deformer_.setOptions(options.deformer);
        changed = true;
      }
      if (change.constraints) {
        changed = true;
        wanted = std::move(*change.constraints);
        if (auto valid = wanted.validate(n); !valid) {
          error = valid.error().message;
        } else {
          auto mask = wanted.constrainedMask(n);
          std::shared_ptr<const System> system = std::move(change.system);
          if (!system && (mask != installedMask || !deformer_.system())) {
            publish(nullptr, false, true);
            if (!ordering_) ordering_ = computeOrdering(model_);  // once per mesh
            auto built = System::build(model_, mask, options.solver, ordering_);
            {
              std::lock_guard lock(mutex_);
              // Overtaken by a change of the constrained set while building: drop it, keeping
              // the pose that came with this change for the next round.
              if (pending_->constraints && !stop_ &&
                  pending_->constraints->constrainedMask(n) != mask) {
                if (change.pose && !pending_->pose && !pending_->resetPose)
                  pending_->pose = std::move(change.pose);
                continue;
              }
            }
            if (!built) {
              error = built.error().message;
            } else {
              system = std::move(built.value());
              std::lock_guard lock(mutex_);
              ++builds_;
            }
          }
          if (system) {
            deformer_.setSystem(std::move(system), wanted);
            installedMask = std::move(mask);
            error.clear();
          } else if (error.empty() || mask == installedMask) {
            deformer_.setTargets(wanted);
            error.clear();
          }
        }
      }
      if (change.resetPose) deformer_.resetPose();
      if (change.pose) deformer_.setPositions(*change.pose);
      if (change.resetPose || change.pose) changed = true;
      if (changed) {
        iterations = 0;
        std::lock_guard lock(mutex_);
        history_.clear();
      }
      const bool canIterate = deformer_.system() && error.empty() && !deformer_.converged() &&
                              (options.maxIterations <= 0 || iterations < options.maxIterations);
      if (canIterate) {
        const IterationStats stats = deformer_.iterate();
        ++iterations;
        if (!std::isfinite(stats.residual) || !std::isfinite(stats.energy))
          error =
              "the solve did not stay finite (targets or coordinates too large for double "
              "precision?)";
        const bool done = !error.empty() || deformer_.converged() ||
                          (options.maxIterations > 0 && iterations >= options.maxIterations);
        publish(&stats, done, false);
      } else {
        publish(nullptr, true, false);
      }
    } catch (const std::exception& e) {
      error = std::string("internal error in the solver: ") + e.what();
      publish(nullptr, true, false);
    }
  }
}

}  // namespace arap

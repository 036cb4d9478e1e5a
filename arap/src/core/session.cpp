#include "arap/session.hpp"

#include <cctype>
#include <cmath>
#include <exception>
#include <functional>
#include <optional>
#include <stdexcept>
#include <utility>

#include "arap/trace.hpp"
#include "parallel.hpp"

namespace arap {

namespace {

// The nice value of a background session's threads (see SessionOptions::background): at +10
// the kernel gives a thread about a tenth of the share of one at 0.
constexpr int kBackgroundNice = 10;

}  // namespace

struct Session::Pending {
  std::optional<Constraints> constraints;
  std::shared_ptr<const System> system;  // built by the caller for `constraints`
  std::optional<Positions> pose;
  bool resetPose = false;
  std::optional<SessionOptions> options;

  bool any() const { return constraints || pose || resetPose || options; }
};

namespace {

// "gpu (device)" → "GPU": how the takeover's messages name a step.
std::string kindOf(const LocalStep& step) {
  std::string kind = step.name().substr(0, step.name().find(' '));
  for (char& c : kind) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return kind;
}

// Where a solve goes on: "the CPU" for the CPU step, else the step's name.
std::string whereOf(const LocalStep& step) {
  return step.name().rfind("cpu", 0) == 0 ? std::string("the CPU") : step.name();
}

}  // namespace

// The local step the deformer sees: the caller's until a fit throws, then the fallback's, which
// does the failed fit again so that the iteration in progress completes as if nothing happened.
class Session::Takeover final : public LocalStep {
 public:
  Takeover(const ArapModel& model, LocalStep& primary) : model_(model), current_(&primary) {}

  /// Sets the factory for the next failure (the worker's current options).
  void setFactory(std::function<std::unique_ptr<LocalStep>(const ArapModel&)> factory) {
    factory_ = std::move(factory);
  }
  std::string name() const override { return current_->name(); }
  double precision() const override { return current_->precision(); }
  void fit(const Positions& current, const FitRequest& out) override {
    try {
      current_->fit(current, out);
      return;
    } catch (const std::exception& e) {
      if (replacement_ || !factory_) throw;
      polishing_.reset();  // a failure of the polishing step itself: the fallback replaces it
      polish_.clear();
      replace(e.what());
    }
    current_->fit(current, out);
  }
  /// The solve has reached the noise of a step coarser than double (see
  /// ConvergenceMonitor::needsPrecision): the fallback's step (the CPU's, in double) finishes
  /// it. Nothing failed, so the caller's step comes back at the next change (restorePrimary).
  /// Returns whether the step changed.
  bool polish(int iterations) {
    if (polishing_ || polishTried_ || replacement_ || !factory_) return false;
    polishTried_ = true;  // once per change, whatever comes of it
    auto next = factory_(model_);
    if (!next || next->precision() >= current_->precision()) return false;
    polishing_ = std::move(next);
    polish_ = kindOf(*current_) + " local step reached its round-off after " +
              std::to_string(iterations) + " iterations; finished on " + whereOf(*polishing_) +
              " in double precision";
    primary_ = current_;
    current_ = polishing_.get();
    switched_ = true;
    return true;
  }
  /// Back to the caller's step after a polish (a new change: speed matters again).
  void restorePrimary() {
    polishTried_ = false;
    if (!polishing_) return;
    current_ = primary_;
    polishing_.reset();
    polish_.clear();
    switched_ = true;
  }
  /// Why the fallback took over; empty while it has not.
  const std::string& message() const { return message_; }
  /// Set while a polish runs (see polish()); empty otherwise.
  const std::string& polishMessage() const { return polish_; }
  /// True once after a takeover: the deformer is to be made again.
  bool takeSwitched() { return std::exchange(switched_, false); }
  bool switched() const { return switched_; }

 private:
  void replace(const std::string& what) {
    const std::string kind = kindOf(*current_);
    std::unique_ptr<LocalStep> next;
    try {
      next = factory_(model_);
    } catch (const std::exception& e) {
      throw std::runtime_error(kind + " local step failed (" + what +
                               "), and so did making the fallback (" + e.what() + ")");
    }
    if (!next)
      throw std::runtime_error(kind + " local step failed (" + what +
                               "), and there is no fallback");
    message_ = kind + " local step failed (" + what + "); continuing on " + whereOf(*next);
    replacement_ = std::move(next);
    current_ = replacement_.get();
    switched_ = true;
  }

  const ArapModel& model_;
  std::function<std::unique_ptr<LocalStep>(const ArapModel&)> factory_;
  std::unique_ptr<LocalStep> replacement_;  // null until the takeover
  std::unique_ptr<LocalStep> polishing_;    // the double step of a polish in progress
  LocalStep* primary_ = nullptr;            // the caller's step, during a polish
  std::string polish_;
  bool polishTried_ = false;  // since the last change
  LocalStep* current_;
  std::string message_;
  bool switched_ = false;
};

Session::Session(const ArapModel& model, LocalStep& local, SessionOptions options)
    : model_(model),
      local_(std::make_unique<Takeover>(model, local)),
      deformer_(std::make_unique<Deformer>(model, *local_, options.deformer)),
      pending_(std::make_unique<Pending>()) {
  local_->setFactory(options.fallbackLocalStep);
  snapshot_.positions = std::make_shared<const Positions>(model.rest.positions);
  snapshot_.idle = true;
  snapshot_.localStep = local.name();
  pending_->options = options;
  worker_ = std::thread([this, background = options.background] {
    if (background) {
      // Measured on the indorelax drag replay (lavapipe, 2 cores): the solver iterating at
      // full speed during a drag took the cores from the renderer's threads; behind them the
      // median frame went from 110 to 88 ms, the scene pass from 29 to 22 ms.
      detail::lowerCurrentThreadPriority(kBackgroundNice);
      detail::ThreadPool::shared().lowerPriority(kBackgroundNice);
    }
    run();
  });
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

SessionSnapshot Session::waitUntilTaken(std::uint64_t change) const {
  std::unique_lock lock(mutex_);
  // The worker publishes after taking in every change (also when it refuses the constraints or
  // drops an overtaken build for a later change), so this returns.
  published_.wait(lock, [&] { return snapshot_.change >= change && !snapshot_.factoring; });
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
    // Outside the lock: it may fit (and so fail over) when not cached.
    std::optional<double> energy;
    if (stats)
      energy = stats->energy;
    else if (deformer_->system() && !factoring && error.empty())
      energy = deformer_->energy();
    if (local_->switched()) idle = false;  // the worker goes on with the fallback's deformer
    std::shared_ptr<Positions> buffer;
    for (auto& b : pool)
      if (b.use_count() == 1) buffer = b;
    if (!buffer) buffer = pool.emplace_back(std::make_shared<Positions>());
    *buffer = deformer_->positions();
    std::lock_guard lock(mutex_);
    snapshot_.positions = buffer;
    ++snapshot_.version;
    snapshot_.change = taken;
    snapshot_.iterations = iterations;
    if (stats) {
      snapshot_.last = *stats;
      history_.push_back(*stats);
    }
    if (energy) snapshot_.energy = *energy;
    snapshot_.converged = deformer_->converged() && !local_->switched();
    snapshot_.idle = idle;
    snapshot_.factoring = factoring;
    snapshot_.system = deformer_->system();
    snapshot_.error = error;
    snapshot_.fallback = local_->message();
    snapshot_.polish = local_->polishMessage();
    snapshot_.localStep = local_->name();
    published_.notify_all();
  };

  // After a takeover: a deformer on the fallback, for its precision (the stopping rule's
  // round-off), from the same pose, system, constraints and targets. Only the acceleration's
  // history and the stopping rule's start over, as after any change.
  auto adoptFallback = [&] {
    if (!local_->takeSwitched()) return;
    auto next = std::make_unique<Deformer>(model_, *local_, options.deformer);
    if (deformer_->system())
      next->setSystem(deformer_->system(), deformer_->constraints());
    else
      next->setTargets(deformer_->constraints());
    next->setPositions(deformer_->positions());
    deformer_ = std::move(next);
  };

  for (;;) {
    Pending change;
    {
      std::unique_lock lock(mutex_);
      const bool busy = local_->switched() ||
                        (deformer_->system() && error.empty() && !deformer_->converged() &&
                         (options.maxIterations <= 0 || iterations < options.maxIterations));
      wake_.wait(lock, [&] { return stop_ || pending_->any() || busy; });
      if (stop_) return;
      change = std::move(*pending_);
      *pending_ = Pending{};
      taken = changes_;
    }
    try {
      adoptFallback();
      bool changed = false;
      if (change.options) {
        options = *change.options;
        deformer_->setOptions(options.deformer);
        local_->setFactory(options.fallbackLocalStep);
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
          if (!system && (mask != installedMask || !deformer_->system())) {
            publish(nullptr, false, true);
            if (!ordering_)  // once per mesh
              ordering_ = computeOrdering(model_, OrderingMethod::Auto, options.solverOptions);
            auto built =
                System::build(model_, mask, options.solver, ordering_, options.solverOptions);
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
            deformer_->setSystem(std::move(system), wanted);
            installedMask = std::move(mask);
            error.clear();
          } else if (error.empty() || mask == installedMask) {
            deformer_->setTargets(wanted);
            error.clear();
          }
        }
      }
      if (change.resetPose) deformer_->resetPose();
      if (change.pose) deformer_->setPositions(*change.pose);
      if (change.resetPose || change.pose) changed = true;
      if (changed) {
        local_->restorePrimary();
        adoptFallback();
        iterations = 0;
        std::lock_guard lock(mutex_);
        history_.clear();
      }
      const bool canIterate = deformer_->system() && error.empty() && !deformer_->converged() &&
                              (options.maxIterations <= 0 || iterations < options.maxIterations);
      if (canIterate) {
        const IterationStats stats = deformer_->iterate();
        ++iterations;
        if (deformer_->monitor().needsPrecision()) local_->polish(iterations);
        adoptFallback();
        if (!std::isfinite(stats.residual) || !std::isfinite(stats.energy))
          error =
              "the solve did not stay finite (targets or coordinates too large for double "
              "precision?)";
        const bool done = !error.empty() || deformer_->converged() ||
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

#include "solver.hpp"

#include <chrono>
#include <cmath>

#include "arap/local_step.hpp"
#include "arap/session.hpp"
#include "deform_job.hpp"

namespace pyarap {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// How often a running solve asks whether it was interrupted (Ctrl+C). The interpreter is taken
// for a moment each time, so not too often; a person does not notice 50 ms.
constexpr std::chrono::milliseconds kPollInterval{50};

}  // namespace

arap::Result<std::unique_ptr<Solver>> Solver::create(SolverSetup setup) {
  if (auto wrong = arap::checkModelOptions(setup.mesh, setup.energy, setup.dimension);
      !wrong.empty())
    return arap::makeError(wrong);
  std::unique_ptr<Solver> solver(new Solver());
  solver->model_ = std::make_unique<arap::ArapModel>(arap::buildModel(
      std::move(setup.mesh), setup.weights, setup.energy, setup.srAlpha, setup.dimension));
  auto choice = app::makeLocalStep(setup.backend, *solver->model_, setup.device);
  if (!choice) return choice.error();
  solver->local_ = std::move(choice->step);
  solver->backendName_ = choice->name;
  solver->reason_ = choice->reason;
  return solver;
}

arap::Result<void> Solver::setConstraints(std::vector<std::uint32_t> fixed,
                                          std::vector<std::vector<std::uint32_t>> groups) {
  const std::size_t n = model_->rest.vertexCount();
  arap::Constraints next;
  next.fixed = fixed;
  for (auto& g : groups) next.handles.push_back({g, {}});
  if (auto valid = next.validate(n); !valid) return valid.error();
  std::lock_guard lock(mutex_);
  if (system_ && next.constrainedMask(n) != system_->constrainedMask()) system_.reset();
  fixed_ = std::move(fixed);
  groups_ = std::move(groups);
  return {};
}

std::size_t Solver::freeVertices() const {
  std::lock_guard lock(mutex_);
  return system_ ? system_->freeCount() : 0;
}

std::string Solver::solverName() const {
  std::lock_guard lock(mutex_);
  return system_ ? system_->solverName() : "";
}

std::string Solver::orderingName() const {
  std::lock_guard lock(mutex_);
  return system_ ? system_->orderingName() : "";
}

std::string Solver::localStepName() const {
  std::lock_guard lock(mutex_);
  return local_->name();
}

arap::Result<SolveResult> Solver::solve(const std::vector<arap::RigidTransform>& targets,
                                        const arap::Positions* initial,
                                        const SolveSettings& settings,
                                        const std::function<bool()>& interrupted, bool& stopped) {
  stopped = false;
  const auto start = Clock::now();
  std::lock_guard lock(mutex_);
  const arap::ArapModel& model = *model_;
  const std::size_t n = model.rest.vertexCount();
  if (targets.size() != groups_.size())
    return arap::makeError("expected " + std::to_string(groups_.size()) +
                           " targets (one per handle group), got " +
                           std::to_string(targets.size()));
  arap::Constraints constraints;
  constraints.fixed = fixed_;
  for (std::size_t g = 0; g < groups_.size(); ++g)
    constraints.handles.push_back({groups_[g], targets[g]});
  if (auto valid = constraints.validate(n); !valid) return valid.error();
  if (auto valid = constraints.validateTargets(model.rest.positions); !valid) return valid.error();

  SolveResult result;
  if (!system_) {
    // The first factorization orders the mesh inside the build, as `arap deform` does, so that
    // its time counts the ordering; later ones reuse one ordering of the mesh.
    const auto mask = constraints.constrainedMask(n);
    double orderingMs = 0;
    if (factorizations_ > 0 && !ordering_) {
      ordering_ = arap::computeOrdering(model);
      orderingMs = ordering_->ms;
    }
    auto built = arap::System::build(model, mask, arap::SolverKind::Auto, ordering_);
    if (!built) return built.error();
    system_ = std::move(built.value());
    ++factorizations_;
    lastFactorizeMs_ = system_->factorizeMs() + orderingMs;
    result.refactored = true;
    result.factorizeMs = lastFactorizeMs_;
  }

  result.backend = backendName_;
  if (settings.maxIterations == 0) {
    // As `arap deform --iterations 0`: the start pose with the targets pasted in.
    result.pose = initial ? *initial : model.rest.positions;
    constraints.applyTargets(model.rest.positions, result.pose);
  } else {
    arap::SessionOptions options;
    options.deformer = {.acceleration = settings.acceleration,
                        .window = settings.window,
                        .tolerance = settings.tolerance};
    options.maxIterations =
        settings.maxIterations > 0 ? settings.maxIterations : app::kMaxIterations;
    // A session of its own for each solve, on the solver's local step and factor: the start
    // is the same as `arap deform`'s (a fresh deformer, no acceleration history), and stopping
    // one for Ctrl+C leaves nothing half done behind. The pose goes in before the constraints,
    // so that the worker, which cannot iterate without a system, starts from it in any case.
    arap::Session session(model, *local_, options);
    if (initial) session.setPose(*initial);
    const std::uint64_t change = session.setConstraints(constraints, system_);
    arap::SessionSnapshot last;
    for (;;) {
      last = session.wait(kPollInterval);
      if (last.idle && last.change >= change) break;
      if (interrupted && interrupted()) {
        stopped = true;
        return result;  // the session stops after its current iteration
      }
    }
    if (!last.error.empty()) return arap::makeError(last.error);
    result.iterations = session.history();
    result.converged = last.converged;
    result.pose = *last.positions;
    if (!last.fallback.empty()) {
      // The device failed mid-run and the CPU step finished the solve; it does the next ones.
      result.backend = "cpu";
      result.fallback = last.fallback;
      local_ = arap::makeCpuLocalStep(model);
      backendName_ = "cpu";
    }
  }
  result.energy = result.backend == "cpu" && !result.iterations.empty()
                      ? result.iterations.back().energy
                      : arap::arapEnergy(model, result.pose);
  if (!result.pose.allFinite() || !std::isfinite(result.energy))
    return arap::makeError(
        "the deformation did not stay finite (coordinates or targets too large for double "
        "precision)");
  result.solveMs = msSince(start);
  return result;
}

app::DeformReport Solver::report(const SolveResult& result, const SolveSettings& settings,
                                 const std::string& scenarioName,
                                 const std::string& meshPath) const {
  std::lock_guard lock(mutex_);
  app::DeformReport r;
  r.scenario = scenarioName;
  r.mesh = meshPath;
  r.vertices = model_->rest.vertexCount();
  r.faces = model_->rest.faceCount();
  r.freeVertices = system_ ? system_->freeCount() : 0;
  r.energyType = model_->energyType;
  r.weightType = model_->weightType;
  r.backend = result.backend;
  r.fallback = result.fallback;
  r.solver = system_ ? system_->solverName() : "";
  r.factorizeMs = lastFactorizeMs_;
  r.ordering = system_ ? system_->orderingName() : "";
  r.acceleration = settings.acceleration;
  r.accelWindow = settings.window;
  r.tolerance = settings.tolerance;
  r.converged = result.converged;
  r.iterations = result.iterations;
  r.energy = result.energy;
  return r;
}

}  // namespace pyarap

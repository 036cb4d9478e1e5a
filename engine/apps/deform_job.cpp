#include "deform_job.hpp"

#include <chrono>
#include <cstdio>
#include <optional>

#include "arap/mesh_io.hpp"
#include "arap/session.hpp"
#include "arap/trace.hpp"

namespace app {

arap::Result<Backend> parseBackend(const std::string& name) {
  if (name == "cpu") return Backend::Cpu;
  if (name == "gpu") return Backend::Gpu;
  if (name == "auto") return Backend::Auto;
  return arap::makeError("unknown backend '" + name + "' (cpu, gpu or auto)");
}

arap::Result<DeformResult> deformScenario(const DeformOptions& options) {
  std::optional<arap::trace::Scope> loading(std::in_place, "load", "io");
  auto scenario = arap::loadScenario(options.scenarioPath);
  if (!scenario) return scenario.error();
  auto meshPath = arap::resolveMeshPath(*scenario, options.scenarioPath, options.meshRoot);
  if (!meshPath) return meshPath.error();
  auto mesh = arap::readMesh(*meshPath);
  if (!mesh) return mesh.error();
  if (auto valid = scenario->constraints.validate(mesh->vertexCount()); !valid)
    return arap::makeError(options.scenarioPath.string() + ": " + valid.error().message);
  if (auto targets = scenario->constraints.validateTargets(mesh->positions); !targets)
    return arap::makeError(options.scenarioPath.string() + ": " + targets.error().message);
  auto dimension = arap::resolveDimension(*scenario, *mesh);
  if (!dimension)
    return arap::makeError(options.scenarioPath.string() + ": " + dimension.error().message);

  loading.reset();
  DeformResult result;
  result.scenario = std::move(*scenario);
  result.meshPath = *meshPath;
  result.model = std::make_unique<arap::ArapModel>(
      arap::buildModel(std::move(*mesh), result.scenario.weights, result.scenario.energy,
                       result.scenario.srAlpha, *dimension));
  const arap::ArapModel& model = *result.model;

  // The system first: a refused system is the likeliest bad input, and needs no device.
  // Cold start: the ordering is computed for this mesh and counts in factorize_ms.
  auto system = arap::System::build(
      model, result.scenario.constraints.constrainedMask(model.rest.vertexCount()),
      arap::SolverKind::Auto, {}, options.solver);
  const std::string orderingName = system ? system.value()->orderingName() : "";
  if (!system)
    return arap::makeError(options.scenarioPath.string() + ": " + system.error().message);

  auto choice = makeLocalStep(options.backend, model, options.deviceName);
  if (!choice) return choice.error();
  result.backend = choice->name;

  result.acceleration = options.acceleration;
  result.accelWindow = options.accelWindow;
  result.tolerance = options.tolerance;
  result.solver = system.value()->solverName();
  result.factorizeMs = system.value()->factorizeMs();
  result.ordering = orderingName;
  result.freeVertices = system.value()->freeCount();

  // The multiresolution start: coarse levels solved first, their pose handed to the session,
  // which then iterates the fine level by the usual rule. Their setup counts as factorization.
  const std::size_t n = model.rest.vertexCount();
  const double fineSetupMs = result.factorizeMs;
  const std::string refusal = arap::multiresRefusal(model);
  const std::string declined = options.multires == arap::MultiresMode::Auto
                                   ? arap::multiresAutoDeclines(n, options.acceleration)
                                   : std::string();
  const bool wantMultires = options.iterations != 0 && refusal.empty() &&
                            options.multires != arap::MultiresMode::Off && declined.empty();
  std::optional<arap::Positions> start;
  if (wantMultires) {
    const auto setup = std::chrono::steady_clock::now();
    auto hierarchy = arap::Hierarchy::build(model);
    arap::MultiresStart coarse(
        hierarchy, result.scenario.constraints,
        {.deformer = {.acceleration = options.acceleration, .window = options.accelWindow}});
    result.factorizeMs +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - setup).count();
    if (coarse.levels() > 0) {
      start = coarse.solve(&result.multires);
      result.multiresReason = std::string(arap::toString(options.multires)) + ": " +
                              std::to_string(n) + " vertices, " + std::to_string(coarse.levels()) +
                              (coarse.levels() == 1 ? " coarse level" : " coarse levels");
    } else {
      result.multiresReason =
          std::string(arap::toString(options.multires)) + ": the mesh has no coarser level";
    }
    if (!coarse.note().empty()) result.multiresReason += " (" + coarse.note() + ")";
  } else {
    result.multiresReason = options.multires == arap::MultiresMode::Off ? "off"
                            : !refusal.empty()
                                ? std::string(arap::toString(options.multires)) + ": " + refusal
                            : options.iterations == 0
                                ? std::string(arap::toString(options.multires)) + ": no iterations"
                                : declined;
  }

  // The same solving session as the editor's, so that both stop by the same rule.
  const int iterations = options.iterations >= 0 ? options.iterations : kMaxIterations;
  arap::SessionOptions sessionOptions;
  sessionOptions.deformer = {.acceleration = options.acceleration,
                             .window = options.accelWindow,
                             .tolerance = options.tolerance};
  sessionOptions.maxIterations = iterations;
  sessionOptions.solverOptions = options.solver;
  arap::Session session(model, *choice->step, sessionOptions);
  arap::SessionSnapshot last = session.latest();
  if (iterations > 0) {
    if (start) session.setPose(*start);  // kept when the constraints are installed after it
    session.setConstraints(result.scenario.constraints, std::move(system.value()));
    const auto began = std::chrono::steady_clock::now();
    for (;;) {
      last = session.wait(std::chrono::milliseconds(1000));
      if (last.idle && last.change > 0) break;
      if (!options.progress) continue;
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
      std::fprintf(stderr, "iteration %d  energy %.9g  %.1f s\n", last.iterations, last.energy,
                   elapsed);
    }
    if (!last.error.empty())
      return arap::makeError(options.scenarioPath.string() + ": " + last.error);
    result.iterations = session.history();
    if (!result.multires.empty()) {
      arap::MultiresLevelStats fine{.level = 0,
                                    .vertices = n,
                                    .iterations = static_cast<int>(result.iterations.size()),
                                    .converged = last.converged,
                                    .weights = std::string(arap::toString(model.weightType))};
      for (const auto& it : result.iterations) fine.ms += it.ms;
      fine.setupMs = fineSetupMs;
      result.multires.push_back(std::move(fine));
    }
    result.converged = last.converged;
    result.deformed = *last.positions;
    if (!last.polish.empty()) {
      // The GPU's float step reached its round-off and the CPU step finished in double.
      result.backend = "cpu";
      result.polish = last.polish;
    }
    if (!last.fallback.empty()) {
      // The device failed mid-run and the CPU step finished the solve: so the result is the
      // CPU's, and the report says which step ended it.
      result.backend = "cpu";
      result.fallback = last.fallback;
    }
  } else {
    result.deformed = model.rest.positions;
    result.scenario.constraints.applyTargets(model.rest.positions, result.deformed);
  }
  // Said by the caller once everything has succeeded, so that a failure prints its error line
  // alone.
  if (!choice->reason.empty() && options.backend == Backend::Auto)
    result.notes.push_back("backend: using the CPU local step (" + choice->reason + ")");
  if (!result.polish.empty()) result.notes.push_back("backend: " + result.polish);
  // Only when the hierarchy was asked for, used, or declined by auto for a mesh of its size:
  // below auto's size there is nothing to say.
  if (options.multires == arap::MultiresMode::On || !result.multires.empty() ||
      (options.multires == arap::MultiresMode::Auto && n >= arap::kMultiresAutoVertices))
    result.notes.push_back("multires: " + result.multiresReason);
  if (!result.fallback.empty()) result.notes.push_back("backend: " + result.fallback);
  // The reported energy is always computed in double on the CPU, whatever the backend.
  result.energy = result.backend == "cpu" && !result.iterations.empty()
                      ? result.iterations.back().energy
                      : arap::arapEnergy(model, result.deformed);
  return result;
}

}  // namespace app

#include "deform_job.hpp"

#include <chrono>
#include <cstdio>

#include "arap/mesh_io.hpp"

namespace app {

arap::Result<Backend> parseBackend(const std::string& name) {
  if (name == "cpu") return Backend::Cpu;
  if (name == "gpu") return Backend::Gpu;
  if (name == "auto") return Backend::Auto;
  return arap::makeError("unknown backend '" + name + "' (cpu, gpu or auto)");
}

arap::Result<DeformResult> deformScenario(const DeformOptions& options) {
  auto scenario = arap::loadScenario(options.scenarioPath);
  if (!scenario) return scenario.error();
  auto meshPath = arap::resolveMeshPath(*scenario, options.scenarioPath, options.meshRoot);
  if (!meshPath) return meshPath.error();
  auto mesh = arap::readMesh(*meshPath);
  if (!mesh) return mesh.error();
  if (auto valid = scenario->constraints.validate(mesh->vertexCount()); !valid)
    return arap::makeError(options.scenarioPath.string() + ": " + valid.error().message);

  DeformResult result;
  result.scenario = std::move(*scenario);
  result.meshPath = *meshPath;
  result.model = std::make_unique<arap::ArapModel>(arap::buildModel(
      std::move(*mesh), result.scenario.weights, result.scenario.energy, result.scenario.srAlpha));
  const arap::ArapModel& model = *result.model;

  // The system first: a refused system is the likeliest bad input, and needs no device.
  // Cold start: the ordering is computed for this mesh and counts in factorize_ms.
  auto system = arap::System::build(
      model, result.scenario.constraints.constrainedMask(model.rest.vertexCount()));
  const std::string orderingName = system ? system.value()->orderingName() : "";
  if (!system)
    return arap::makeError(options.scenarioPath.string() + ": " + system.error().message);

  auto choice = makeLocalStep(options.backend, model, options.deviceName);
  if (!choice) return choice.error();
  if (!choice->reason.empty() && options.backend == Backend::Auto && options.progress)
    std::fprintf(stderr, "backend: using the CPU local step (%s)\n", choice->reason.c_str());
  result.backend = choice->name;

  result.acceleration = options.acceleration;
  result.accelWindow = options.accelWindow;
  result.tolerance = options.tolerance;
  arap::Deformer deformer(model, *choice->step,
                          {.acceleration = options.acceleration,
                           .window = options.accelWindow,
                           .tolerance = options.tolerance});
  deformer.setSystem(std::move(system.value()), result.scenario.constraints);
  result.solver = deformer.system()->solverName();
  result.factorizeMs = deformer.system()->factorizeMs();
  result.ordering = orderingName;
  result.freeVertices = deformer.system()->freeCount();

  const int iterations = options.iterations >= 0 ? options.iterations : kMaxIterations;
  const auto start = std::chrono::steady_clock::now();
  auto lastLine = start;
  auto progress = [&](int k, const arap::IterationStats& s) {
    if (!options.progress) return;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start).count();
    if (elapsed < 1.0 ||
        (std::chrono::duration<double>(now - lastLine).count() < 1.0 && k != iterations))
      return;
    lastLine = now;
    std::fprintf(stderr, "iteration %d/%d  energy %.9g  %.1f s\n", k, iterations, s.energy,
                 elapsed);
  };
  result.iterations = deformer.run(iterations, std::nullopt, progress);
  result.converged = deformer.converged();
  result.deformed = deformer.positions();
  // The reported energy is always refit in double on the CPU, whatever the backend.
  result.energy =
      result.backend == "cpu" ? deformer.energy() : arap::arapEnergy(model, result.deformed);
  return result;
}

}  // namespace app

// `arap deform SCENARIO.json`: deform in batch, write the mesh and a JSON report.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "arap/mesh_io.hpp"
#include "commands.hpp"
#include "deform_job.hpp"
#include "deform_report.hpp"

namespace app {

namespace {

struct DeformArgs {
  std::string scenario;
  int iterations = -1;
  double tolerance = arap::kDefaultTolerance;
  std::string accel = "lbfgs";
  int accelWindow = 5;
  std::string backend = "auto";
  std::string device;
  std::string meshRoot;
  std::string output;
  std::string report;
  std::string trace;
  std::string multires = "auto";
  unsigned threads = 0;  // the solver's thread budget (0: the machine's cores)
};

bool writableMeshExtension(const std::filesystem::path& p) {
  const std::string ext = arap::lowerExtension(p);
  return ext == ".obj" || ext == ".ply" || ext == ".mesh" || ext == ".msh" || ext == ".node" ||
         ext == ".ele";
}

int runDeform(const DeformArgs& args) {
  if (!args.output.empty() && !writableMeshExtension(args.output))
    return badInput("-o " + args.output +
                    ": the output must end in .obj or .ply (or, for a volume, .mesh, .msh, "
                    ".node or .ele)");
  auto backend = parseBackend(args.backend);
  if (!backend) return badInput(backend.error().message);
  if (args.tolerance < 0 || !std::isfinite(args.tolerance))
    return badInput("--tolerance must be a finite number ≥ 0");
  auto accel = arap::parseAcceleration(args.accel);
  if (!accel) return badInput("--accel must be none, anderson or lbfgs");
  auto multires = arap::parseMultiresMode(args.multires);
  if (!multires) return badInput("--multires must be auto, on or off");

  DeformOptions options;
  options.scenarioPath = args.scenario;
  options.meshRoot = args.meshRoot;
  options.iterations = args.iterations;
  options.tolerance = args.tolerance;
  options.acceleration = *accel;
  options.accelWindow = args.accelWindow;
  options.backend = *backend;
  options.deviceName = args.device;
  options.solver.threads = args.threads;
  options.multires = *multires;
  auto result = deformScenario(options);
  if (!result) return badInput(result.error().message);

  // A result that is not finite is bad input (targets or a mesh too far out for doubles), named
  // as such rather than left to fail as an unwritable output.
  if (auto targets = result->scenario.constraints.validateTargets(result->model->rest.positions);
      !targets)
    return badInput(args.scenario + ": " + targets.error().message);
  if (!result->deformed.allFinite() || !std::isfinite(result->energy))
    return badInput(args.scenario +
                    ": the deformation did not stay finite (coordinates or targets too large "
                    "for double precision)");

  // The mesh and the report are written together or not at all.
  std::vector<arap::OutputFile> outputs;
  if (!args.output.empty()) {
    auto files = arap::formatMeshFiles(
        args.output,
        {result->deformed, result->model->rest.triangles, result->model->rest.tetrahedra});
    if (!files) return badInput(files.error().message);
    for (auto& file : *files) outputs.push_back(std::move(file));
  }
  if (!args.report.empty()) outputs.push_back({args.report, reportJson(reportOf(*result))});
  if (auto w = arap::writeFilesAtomically(outputs); !w) return badInput(w.error().message);
  for (const auto& note : result->notes) std::fprintf(stderr, "%s\n", note.c_str());
  std::fprintf(stderr, "%s: %zu vertices (%zu free), %zu iterations, energy %.9g, %s, %s\n",
               printable(result->scenario.name).c_str(), result->model->rest.vertexCount(),
               result->freeVertices, result->iterations.size(), result->energy,
               result->backend.c_str(), result->solver.c_str());
  return 0;
}

}  // namespace

void registerDeform(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<DeformArgs>();
  CLI::App* cmd = app.add_subcommand("deform", "Deform a mesh as a scenario file says");
  cmd->add_option("scenario", args->scenario, "scenario file (JSON)")->required();
  cmd->add_option("--iterations", args->iterations,
                  "at most this many local/global iterations (default: until converged)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--tolerance", args->tolerance,
                  "converged when the estimated RMS distance to the solution is under this "
                  "fraction of the bounding-box diagonal (default 1e-8; 0: run every iteration)");
  cmd->add_option("--accel", args->accel, "acceleration: lbfgs (default), anderson or none");
  cmd->add_option("--accel-window", args->accelWindow,
                  "the acceleration's history length m, Anderson's or L-BFGS's (default 5)")
      ->check(CLI::Range(1, 50));
  cmd->add_option("--backend", args->backend, kBackendHelp);
  cmd->add_option("--device", args->device, "Vulkan device name (substring)");
  cmd->add_option("--mesh-root", args->meshRoot, "folder the scenario's mesh path is relative to");
  cmd->add_option("-o,--output", args->output,
                  "deformed mesh (.obj, .ply; a volume also .mesh, .node/.ele or .msh)");
  cmd->add_option("--report", args->report, "JSON report: timings and energy per iteration");
  cmd->add_option(
      "--multires", args->multires,
      "start from coarser meshes' solution: auto (from 30k vertices, not with lbfgs), on or off");
  cmd->add_option("--threads", args->threads,
                  "the solver's thread budget: partitions of the factorization (0: all cores)");
  addTraceOption(cmd, args->trace);
  cmd->callback([args, &runner] {
    runner.run = [args] {
      return runTraced(args->trace, "deform", [&] { return runDeform(*args); });
    };
  });
}

}  // namespace app

// `arap bench MESH...`: factorization and per-iteration timings on the bend rule, as JSON.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "arap/deformer.hpp"
#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/multires.hpp"
#include "arap/scenario.hpp"
#include "arap/system.hpp"
#include "commands.hpp"
#include "deform_job.hpp"

namespace app {

namespace {

struct BenchArgs {
  std::vector<std::string> meshes;
  int iterations = 20;
  int factorizations = 3;
  int plainLimit = 3000;
  int accelLimit = kMaxIterations;
  int window = 5;
  std::string accel = "lbfgs";
  std::string backend = "cpu";
  std::string weights = "cotan_clamped";
  std::string energy = "spokes";
  std::string multires = "auto";
  unsigned threads = 0;  // the solver's thread budget (0: the machine's cores)
  std::string output;
  std::string trace;
};

double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

// The accelerated runs' options: --accel (checked against the names parseAcceleration knows)
// and --accel-window.
arap::DeformerOptions acceleratedOptions(const BenchArgs& args) {
  return {.acceleration = *arap::parseAcceleration(args.accel), .window = args.window};
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// One run from the rest pose (targets pasted in) until converged or `limit` iterations.
struct ConvergeRun {
  std::vector<arap::IterationStats> iterations;
  bool converged = false;
  arap::Positions positions;  // the last pose
};

ConvergeRun converge(const arap::ArapModel& model, arap::LocalStep& step,
                     const std::shared_ptr<const arap::System>& system,
                     const arap::Constraints& constraints, arap::DeformerOptions options, int limit,
                     const arap::Positions* start = nullptr) {
  arap::Deformer deformer(model, step, options);
  deformer.setSystem(system, constraints);
  if (start) deformer.setPositions(*start);
  ConvergeRun run;
  run.iterations = deformer.run(limit);
  run.converged = deformer.converged();
  run.positions = deformer.positions();
  if (deformer.monitor().needsPrecision()) {
    // The GPU's float step reached its round-off: the CPU step finishes in double, as the
    // solving session does for `arap deform` (see arap/convergence.hpp).
    auto cpu = arap::makeCpuLocalStep(model);
    arap::Deformer polish(model, *cpu, options);
    polish.setSystem(system, constraints);
    polish.setPositions(run.positions);
    const int left = limit - static_cast<int>(run.iterations.size());
    for (const auto& stats : polish.run(left)) run.iterations.push_back(stats);
    run.converged = polish.converged();
    run.positions = polish.positions();
  }
  return run;
}

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b);
}

nlohmann::json timeToEnergy(const ConvergeRun& run, double factorizeMs, double goal) {
  double ms = factorizeMs;
  for (std::size_t k = 0; k < run.iterations.size(); ++k) {
    ms += run.iterations[k].ms;
    if (run.iterations[k].energy <= goal) return {{"iterations", k + 1}, {"ms", ms}};
  }
  return nullptr;
}

nlohmann::json describe(const ConvergeRun& run, double factorizeMs) {
  double ms = 0;
  int accelerated = 0;
  for (const auto& it : run.iterations) {
    ms += it.ms;
    accelerated += it.accelerated;
  }
  return {{"converged", run.converged},
          {"iterations", run.iterations.size()},
          {"accelerated", accelerated},
          {"iterations_ms", ms},
          {"ms", factorizeMs + ms},
          {"energy", run.iterations.empty() ? 0.0 : run.iterations.back().energy}};
}

// A cold multiresolution run: the hierarchy, every coarse level's system, the coarse solves,
// then the fine level from their pose until converged; `factorizeMs` is the fine system's.
nlohmann::json multiresRun(const arap::ArapModel& model, arap::LocalStep& step,
                           const std::shared_ptr<const arap::System>& system,
                           const arap::Constraints& constraints, double factorizeMs,
                           const BenchArgs& args, const ConvergeRun& accelerated) {
  const auto start = std::chrono::steady_clock::now();
  const auto hierarchy = arap::Hierarchy::build(model);
  arap::MultiresStart coarse(hierarchy, constraints, {.deformer = acceleratedOptions(args)});
  const double setupMs = msSince(start);
  std::vector<arap::MultiresLevelStats> levels;
  const auto solving = std::chrono::steady_clock::now();
  const arap::Positions pose = coarse.solve(&levels);
  const double coarseMs = msSince(solving);
  const ConvergeRun fine =
      converge(model, step, system, constraints, acceleratedOptions(args), args.accelLimit, &pose);
  nlohmann::json out = describe(fine, factorizeMs + setupMs + coarseMs);
  nlohmann::json list = nlohmann::json::array();
  for (const auto& l : levels)
    list.push_back({{"level", l.level},
                    {"vertices", l.vertices},
                    {"weights", l.weights},
                    {"setup_ms", l.setupMs},
                    {"iterations", l.iterations},
                    {"ms", l.ms},
                    {"converged", l.converged}});
  out["levels"] = std::move(list);
  out["hierarchy_ms"] = hierarchy->ms();
  out["setup_ms"] = setupMs;  // the hierarchy and every coarse level's system
  out["coarse_ms"] = coarseMs;
  if (!coarse.note().empty()) out["note"] = coarse.note();
  if (fine.converged && accelerated.converged)
    out["rms_to_accelerated_over_diagonal"] =
        rmsOverDiagonal(fine.positions, accelerated.positions);
  return out;
}

// Milliseconds (factorization included) and iterations until the energy first reaches `goal`.
arap::Result<nlohmann::json> benchOne(const std::string& name, arap::Mesh mesh,
                                      const BenchArgs& args, Backend backend,
                                      arap::WeightType weights, arap::EnergyType energy,
                                      arap::MultiresMode multires) {
  const arap::Scenario bend = makeBendScenario(mesh);
  // A second constrained set for refactorization: the same rule over 15 % of the long axis.
  const arap::Scenario wider = makeBendScenario(mesh, 0.15);
  // The bend keeps a planar mesh in its plane (its axis is then z), so such a mesh is solved
  // in 2D, as a scenario without "dimension" would be.
  arap::Scenario asked = bend;
  asked.energy = energy;
  auto dimension = arap::resolveDimension(asked, mesh);
  if (!dimension) return arap::makeError(name + ": " + dimension.error().message);
  auto start = std::chrono::steady_clock::now();
  const arap::ArapModel model =
      arap::buildModel(std::move(mesh), weights, energy, arap::kDefaultSrAlpha, *dimension);
  const double modelMs = msSince(start);
  auto choice = makeLocalStep(backend, model);
  if (!choice) return choice.error();

  // Cold: a mesh with its constraint set to a usable factor, the ordering included. Warm: a
  // different constraint set on the same mesh, reusing the mesh's ordering.
  std::vector<double> coldMs, warmMs;
  std::shared_ptr<const arap::System> system;
  std::shared_ptr<const arap::Ordering> ordering;
  const auto n = model.rest.vertexCount();
  const arap::SolverOptions solverOptions{.threads = args.threads};
  const unsigned solverThreads =
      args.threads != 0 ? args.threads : std::thread::hardware_concurrency();
  for (int k = 0; k < std::max(1, args.factorizations); ++k) {
    auto built = arap::System::build(model, bend.constraints.constrainedMask(n),
                                     arap::SolverKind::Auto, {}, solverOptions);
    if (!built) return arap::makeError(name + ": " + built.error().message);
    coldMs.push_back(built.value()->factorizeMs());
    system = std::move(built.value());
    if (k == 0) ordering = arap::computeOrdering(model, arap::OrderingMethod::Auto, solverOptions);
    auto other = arap::System::build(model, wider.constraints.constrainedMask(n),
                                     arap::SolverKind::Auto, ordering, solverOptions);
    if (!other) return arap::makeError(name + ": " + other.error().message);
    warmMs.push_back(other.value()->factorizeMs());
  }
  const double factorizeMs = median(coldMs);

  // Per-iteration cost: plain iterations from the rest pose.
  arap::Deformer deformer(model, *choice->step, {.acceleration = arap::Acceleration::None});
  deformer.setSystem(system, bend.constraints);
  const double initialEnergy = deformer.energy();
  std::vector<double> local, global, total;
  for (int k = 0; k < args.iterations; ++k) {
    const auto s = deformer.iterate();
    local.push_back(s.localMs);
    global.push_back(s.globalMs);
    total.push_back(s.ms);
  }

  // To convergence, without and with acceleration, under the default stopping rule.
  const ConvergeRun plain = converge(model, *choice->step, system, bend.constraints,
                                     {.acceleration = arap::Acceleration::None}, args.plainLimit);
  const ConvergeRun accelerated = converge(model, *choice->step, system, bend.constraints,
                                           acceleratedOptions(args), args.accelLimit);
  std::vector<double> accelIteration;
  for (const auto& it : accelerated.iterations) accelIteration.push_back(it.ms);
  nlohmann::json toPlain1000 = nullptr;
  if (plain.iterations.size() >= 1000) {
    const double goal = plain.iterations[999].energy * (1 + 1e-9);
    toPlain1000 = {{"energy", plain.iterations[999].energy},
                   {"none", timeToEnergy(plain, factorizeMs, goal)},
                   {"accelerated", timeToEnergy(accelerated, factorizeMs, goal)}};
  }
  const bool useMultires =
      arap::multiresRefusal(model).empty() &&
      (multires == arap::MultiresMode::On ||
       (multires == arap::MultiresMode::Auto &&
        arap::multiresAutoDeclines(model.rest.vertexCount(), acceleratedOptions(args).acceleration)
            .empty()));
  nlohmann::json multiresFigures = nullptr;
  if (useMultires)
    multiresFigures =
        multiresRun(model, *choice->step, system, bend.constraints, factorizeMs, args, accelerated);
  return nlohmann::json{{"mesh", name},
                        {"vertices", model.rest.vertexCount()},
                        {"faces", model.rest.faceCount()},
                        {"tetrahedra", model.rest.tetCount()},
                        {"dimension", model.dimension},
                        {"free_vertices", system->freeCount()},
                        {"weights", std::string(arap::toString(weights))},
                        {"energy_type", std::string(arap::toString(energy))},
                        {"backend", choice->name},
                        {"solver", system->solverName()},
                        {"ordering", system->orderingName()},
                        {"threads", solverThreads},
                        {"partitions", system->partitions()},
                        {"model_ms", modelMs},
                        {"factorize_ms", factorizeMs},
                        {"ordering_ms", system->orderingMs()},
                        {"refactorize_ms", median(warmMs)},
                        {"factor_nonzeros", system->factorNonZeros()},
                        {"iterations", args.iterations},
                        {"local_ms", median(local)},
                        {"global_ms", median(global)},
                        {"iteration_ms", median(total)},
                        {"accelerated_iteration_ms", median(accelIteration)},
                        {"initial_energy", initialEnergy},
                        {"converge",
                         {{"tolerance", arap::kDefaultTolerance},
                          {"none", describe(plain, factorizeMs)},
                          {"accelerated", describe(accelerated, factorizeMs)},
                          {"acceleration", args.accel},
                          {"multires", multiresFigures}}},
                        {"to_plain_1000_energy", toPlain1000}};
}

int runBench(const BenchArgs& args) {
  auto backend = parseBackend(args.backend);
  if (!backend) return badInput(backend.error().message);
  auto weights = arap::parseWeightType(args.weights);
  if (!weights) return badInput("unknown weights '" + args.weights + "'");
  auto energy = arap::parseEnergyType(args.energy);
  if (!energy) return badInput("unknown energy '" + args.energy + "'");
  auto multires = arap::parseMultiresMode(args.multires);
  if (!multires) return badInput("--multires must be auto, on or off");

  nlohmann::json out = nlohmann::json::array();
  auto run = [&](const std::string& name, arap::Mesh mesh) -> int {
    auto r = benchOne(name, std::move(mesh), args, *backend, *weights, *energy, *multires);
    if (!r) return badInput(r.error().message);
    const auto& c = (*r)["converge"];
    if (!c["multires"].is_null())
      std::fprintf(
          stderr,
          "%s: multires converged=%d in %d fine iterations / %.0f ms (setup %.0f ms, "
          "coarse levels %.0f ms); plain-start accelerated converged=%d / %.0f ms\n",
          name.c_str(), c["multires"]["converged"].get<bool>() ? 1 : 0,
          c["multires"]["iterations"].get<int>(), c["multires"]["ms"].get<double>(),
          c["multires"]["setup_ms"].get<double>(), c["multires"]["coarse_ms"].get<double>(),
          c["accelerated"]["converged"].get<bool>() ? 1 : 0, c["accelerated"]["ms"].get<double>());
    std::fprintf(stderr,
                 "%s: factorize %.1f ms (again %.1f), iteration %.2f ms (local %.2f, global "
                 "%.2f), converged in %d iterations / %.0f ms accelerated, %d / %.0f ms plain\n",
                 name.c_str(), (*r)["factorize_ms"].get<double>(),
                 (*r)["refactorize_ms"].get<double>(), (*r)["iteration_ms"].get<double>(),
                 (*r)["local_ms"].get<double>(), (*r)["global_ms"].get<double>(),
                 c["accelerated"]["iterations"].get<int>(), c["accelerated"]["ms"].get<double>(),
                 c["none"]["iterations"].get<int>(), c["none"]["ms"].get<double>());
    out.push_back(std::move(*r));
    return 0;
  };
  if (args.meshes.empty()) {
    if (int rc = run("tube (built in)", arap::makeTube()); rc) return rc;
  }
  for (const auto& path : args.meshes) {
    auto mesh = arap::readMesh(path);
    if (!mesh) return badInput(mesh.error().message);
    if (int rc = run(path, std::move(*mesh)); rc) return rc;
  }
  const std::string text = out.dump(2) + "\n";
  if (!args.output.empty()) {
    if (auto w = arap::writeFileAtomically(args.output, text); !w)
      return badInput(w.error().message);
  }
  std::cout << text;
  return 0;
}

}  // namespace

void registerBench(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand("bench",
                                     "Time factorization and iterations on meshes (first 10 % of "
                                     "the long axis fixed, last 10 % moved)");
  cmd->add_option("meshes", args->meshes, "meshes to time (default: the built-in tube)");
  cmd->add_option("--iterations", args->iterations, "iterations to time")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--factorizations", args->factorizations, "factorizations to time")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--backend", args->backend, kBackendHelp);
  cmd->add_option("--plain-limit", args->plainLimit,
                  "most plain iterations of the run to convergence without acceleration")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--accel-limit", args->accelLimit,
                  "most iterations of the accelerated run to convergence (igea: about 720 with "
                  "lbfgs, 5,400 with anderson)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--accel", args->accel, "the accelerated runs' acceleration: anderson or lbfgs")
      ->check(CLI::IsMember({"anderson", "lbfgs"}));
  cmd->add_option("--accel-window", args->window,
                  "the acceleration's history length m (Anderson's or L-BFGS's)")
      ->check(CLI::Range(1, 50));
  cmd->add_option("--weights", args->weights, "cotan, cotan_clamped or uniform");
  cmd->add_option("--energy", args->energy, "spokes, spokes_and_rims, sr_arap or elements");
  cmd->add_option(
      "--multires", args->multires,
      "also time a multiresolution run: auto (from 30k vertices, not with lbfgs), on or off");
  cmd->add_option("--threads", args->threads,
                  "the solver's thread budget: partitions of the factorization (0: all cores)");
  cmd->add_option("-o,--output", args->output, "also write the JSON here");
  addTraceOption(cmd, args->trace);
  cmd->callback([args, &runner] {
    runner.run = [args] {
      return runTraced(args->trace, "bench", [&] { return runBench(*args); });
    };
  });
}

}  // namespace app

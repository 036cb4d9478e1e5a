// `arap bench MESH...`: factorization and per-iteration timings on the bend rule, as JSON.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "arap/deformer.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "commands.hpp"
#include "deform_job.hpp"

namespace app {

namespace {

struct BenchArgs {
  std::vector<std::string> meshes;
  int iterations = 20;
  int factorizations = 3;
  std::string backend = "cpu";
  std::string weights = "cotan_clamped";
  std::string energy = "spokes";
  std::string output;
  std::string trace;
};

double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

arap::Result<nlohmann::json> benchOne(const std::string& name, arap::Mesh mesh,
                                      const BenchArgs& args, Backend backend,
                                      arap::WeightType weights, arap::EnergyType energy) {
  const arap::Scenario bend = makeBendScenario(mesh);
  auto start = std::chrono::steady_clock::now();
  const arap::ArapModel model = arap::buildModel(std::move(mesh), weights, energy);
  const double modelMs = msSince(start);
  auto choice = makeLocalStep(backend, model);
  if (!choice) return choice.error();

  // Each factorization is what a change of the constrained set costs.
  std::vector<double> buildMs, factorMs;
  std::shared_ptr<const arap::System> system;
  const auto mask = bend.constraints.constrainedMask(model.rest.vertexCount());
  for (int k = 0; k < std::max(1, args.factorizations); ++k) {
    start = std::chrono::steady_clock::now();
    auto built = arap::System::build(model, mask);
    if (!built) return arap::makeError(name + ": " + built.error().message);
    buildMs.push_back(msSince(start));
    factorMs.push_back(built.value()->factorizeMs());
    system = std::move(built.value());
  }

  arap::Deformer deformer(model, *choice->step);
  deformer.setSystem(system, bend.constraints);
  const double initialEnergy = deformer.energy();
  std::vector<double> local, global, total;
  nlohmann::json energies = nlohmann::json::array();
  for (int k = 0; k < args.iterations; ++k) {
    const auto s = deformer.iterate();
    local.push_back(s.localMs);
    global.push_back(s.globalMs);
    total.push_back(s.localMs + s.globalMs);
    energies.push_back(s.energy);
  }
  return nlohmann::json{{"mesh", name},
                        {"vertices", model.rest.vertexCount()},
                        {"faces", model.rest.faceCount()},
                        {"free_vertices", system->freeCount()},
                        {"weights", std::string(arap::toString(weights))},
                        {"energy_type", std::string(arap::toString(energy))},
                        {"backend", choice->name},
                        {"solver", system->solverName()},
                        {"threads", std::thread::hardware_concurrency()},
                        {"model_ms", modelMs},
                        {"system_build_ms", median(buildMs)},
                        {"factorize_ms", median(factorMs)},
                        {"factor_nonzeros", system->factorNonZeros()},
                        {"iterations", args.iterations},
                        {"local_ms", median(local)},
                        {"global_ms", median(global)},
                        {"iteration_ms", median(total)},
                        {"initial_energy", initialEnergy},
                        {"final_energy", deformer.energy()},
                        {"energies", energies}};
}

int runBench(const BenchArgs& args) {
  auto backend = parseBackend(args.backend);
  if (!backend) return badInput(backend.error().message);
  auto weights = arap::parseWeightType(args.weights);
  if (!weights) return badInput("unknown weights '" + args.weights + "'");
  auto energy = arap::parseEnergyType(args.energy);
  if (!energy) return badInput("unknown energy '" + args.energy + "'");

  nlohmann::json out = nlohmann::json::array();
  auto run = [&](const std::string& name, arap::Mesh mesh) -> int {
    auto r = benchOne(name, std::move(mesh), args, *backend, *weights, *energy);
    if (!r) return badInput(r.error().message);
    std::cerr << name << ": factorize " << (*r)["factorize_ms"].get<double>() << " ms, iteration "
              << (*r)["iteration_ms"].get<double>() << " ms (local "
              << (*r)["local_ms"].get<double>() << ", global " << (*r)["global_ms"].get<double>()
              << ")\n";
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
  cmd->add_option("--weights", args->weights, "cotan, cotan_clamped or uniform");
  cmd->add_option("--energy", args->energy, "spokes or spokes_and_rims");
  cmd->add_option("-o,--output", args->output, "also write the JSON here");
  addTraceOption(cmd, args->trace);
  cmd->callback([args, &runner] {
    runner.run = [args] {
      return runTraced(args->trace, "bench", [&] { return runBench(*args); });
    };
  });
}

}  // namespace app

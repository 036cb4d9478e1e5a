// gpu_bench [MESH...] [--tube VERTICES] [--tets TETRAHEDRA] [--energy NAME] [--reps N]
// [--iterations N]: the local step (cotan_clamped weights; spokes unless --energy says
// otherwise) on the GPU, on the CPU (arap::makeCpuLocalStep, all cores) and as a scalar
// single-thread spokes loop, then whole local/global iterations of the bend rule with each step.
// --tube adds a generated tube of about that many vertices (e.g. 1000000), --tets a generated
// tetrahedral bar (arap::makeTetBar, 4k × k × k cells) of about that many tetrahedra. Prints
// JSON, milliseconds as medians over the repetitions.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "arap/deformer.hpp"
#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "engine/gpu/context.hpp"
#include "engine/gpu/gpu_local_step.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// CPU time of the whole process, every thread (lavapipe's included), in milliseconds. On a
// machine shared with other work, wall time mostly measures the neighbours; this does not.
double processCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

struct Timing {
  double wallMs = 0;  // median
  double cpuMs = 0;   // median of the process CPU time per call
};

// Each of `contenders` once per round, `reps` rounds after a warm-up round (first dispatches and
// page faults): medians per contender.
Timing median(const std::vector<double>& wall, const std::vector<double>& cpu) {
  return {median(wall), median(cpu)};
}
std::vector<Timing> timeInterleaved(int reps,
                                    const std::vector<std::function<void()>>& contenders) {
  for (const auto& f : contenders) f();
  std::vector<std::vector<double>> wall(contenders.size()), cpu(contenders.size());
  for (int r = 0; r < reps; ++r)
    for (std::size_t c = 0; c < contenders.size(); ++c) {
      const auto t = Clock::now();
      const double start = processCpuMs();
      contenders[c]();
      cpu[c].push_back(processCpuMs() - start);
      wall[c].push_back(msSince(t));
    }
  std::vector<Timing> out;
  for (std::size_t c = 0; c < contenders.size(); ++c) out.push_back(median(wall[c], cpu[c]));
  return out;
}

// The same work as the local step, one vertex after the other on one thread, with plain loops
// over the CSR arrays: the baseline for the "faster than scalar" target.
void scalarLocalStep(const arap::ArapModel& model, const arap::Positions& q, arap::Rotations& rot,
                     arap::Positions& rhs) {
  const auto& t = model.topology;
  const arap::Positions& p = model.rest.positions;
  const std::size_t n = t.vertexCount();
  rot.resize(static_cast<Eigen::Index>(n), 9);
  rhs.resize(static_cast<Eigen::Index>(n), 3);
  for (std::uint32_t i = 0; i < n; ++i) {
    double s[9] = {};
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      const std::uint32_t j = t.neighbors[k];
      const double w = model.edgeWeights[k];
      double e[3], f[3];
      for (int c = 0; c < 3; ++c) {
        e[c] = p(i, c) - p(j, c);
        f[c] = q(i, c) - q(j, c);
      }
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) s[3 * r + c] += w * e[r] * f[c];
    }
    Eigen::Matrix3d r =
        arap::closestRotation(Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(s));
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) rot(i, 3 * a + b) = r(a, b);
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    double b[3] = {};
    for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
      const std::uint32_t j = t.neighbors[k];
      const double h = 0.5 * model.edgeWeights[k];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          b[r] += h * (rot(i, 3 * r + c) + rot(j, 3 * r + c)) * (p(i, c) - p(j, c));
    }
    for (int c = 0; c < 3; ++c) rhs(i, c) = b[c];
  }
}

// Whole local/global iterations of the bend with each step, the two deformers taking turns so
// that both see the same load. Plain iterations (no acceleration): an accelerated step refused
// on one side and not on the other would make the two runs do different work.
nlohmann::json iterations(const arap::ArapModel& model, arap::LocalStep& gpu, arap::LocalStep& cpu,
                          const std::shared_ptr<const arap::System>& system,
                          const arap::Constraints& constraints, int count) {
  arap::DeformerOptions plain;
  plain.acceleration = arap::Acceleration::None;
  arap::Deformer onGpu(model, gpu, plain), onCpu(model, cpu, plain);
  arap::Deformer* deformers[] = {&onGpu, &onCpu};
  for (arap::Deformer* d : deformers) {
    d->setSystem(system, constraints);
    d->iterate();  // warm-up
    d->resetPose();
  }
  std::vector<double> local[2], global[2], total[2], cpuTime[2];
  double energy[2] = {};
  for (int k = 0; k < count; ++k)
    for (int d = 0; d < 2; ++d) {
      const auto t = Clock::now();
      const double c = processCpuMs();
      const auto stats = deformers[d]->iterate();
      cpuTime[d].push_back(processCpuMs() - c);
      total[d].push_back(msSince(t));
      local[d].push_back(stats.localMs);
      global[d].push_back(stats.globalMs);
      energy[d] = stats.energy;
    }
  nlohmann::json out;
  for (int d = 0; d < 2; ++d)
    out[d == 0 ? "gpu" : "cpu"] = {{"local_ms", median(local[d])},
                                   {"global_ms", median(global[d])},
                                   {"iteration_ms", median(total[d])},
                                   {"iteration_process_cpu_ms", median(cpuTime[d])},
                                   {"energy_after", energy[d]}};
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> meshes;
  int reps = 20;
  int iterationCount = 10;
  long tubeVertices = 0;
  long barTets = 0;
  arap::EnergyType energyType = arap::EnergyType::Spokes;
  for (int a = 1; a < argc; ++a) {
    std::string arg = argv[a];
    if (arg == "--reps" && a + 1 < argc) {
      reps = std::atoi(argv[++a]);
    } else if (arg == "--iterations" && a + 1 < argc) {
      iterationCount = std::atoi(argv[++a]);
    } else if (arg == "--tube" && a + 1 < argc) {
      tubeVertices = std::atol(argv[++a]);
    } else if (arg == "--tets" && a + 1 < argc) {
      barTets = std::atol(argv[++a]);
    } else if (arg == "--energy" && a + 1 < argc) {
      auto parsed = arap::parseEnergyType(argv[++a]);
      if (!parsed) {
        std::fprintf(stderr, "error: unknown energy '%s'\n", argv[a]);
        return 2;
      }
      energyType = *parsed;
    } else if (arg.rfind("--", 0) == 0) {
      std::fprintf(stderr,
                   "usage: gpu_bench [MESH...] [--tube VERTICES] [--tets TETRAHEDRA] "
                   "[--energy NAME] [--reps N] [--iterations N]\n");
      return 2;
    } else {
      meshes.push_back(arg);
    }
  }
  if (meshes.empty() && tubeVertices == 0 && barTets == 0) {
    const std::filesystem::path shared = ARAP_SHARED_DIR;
    meshes = {(shared / "meshes/indorelax.obj").string(), (shared / "meshes/igea.obj").string()};
  }

  auto context = engine::gpu::Context::create({});
  if (!context) {
    std::fprintf(stderr, "error: %s\n", context.error().message.c_str());
    return 2;
  }
  nlohmann::json out;
  out["device"] = context.value()->deviceName();
  out["cpu_threads"] = std::thread::hardware_concurrency();
  out["energy"] = arap::toString(energyType);
  out["weights"] = "cotan_clamped";
  out["repetitions"] = reps;
  // "tube" and "tet bar" stand for the generated meshes.
  if (tubeVertices > 0) meshes.push_back("tube");
  if (barTets > 0) meshes.push_back("tet bar");
  for (const auto& path : meshes) {
    // A tube four times as long as it is round: (4s + 1) s vertices for s sides.
    const int sides = std::max(3, static_cast<int>(std::lround(std::sqrt(tubeVertices / 4.0))));
    // A bar of 4k × k × k cells, six tetrahedra each.
    const int cells = std::max(1, static_cast<int>(std::lround(std::cbrt(barTets / 24.0))));
    auto mesh = path == "tube" ? arap::Result<arap::Mesh>(arap::makeTube(4 * sides, sides))
                : path == "tet bar"
                    ? arap::Result<arap::Mesh>(arap::makeTetBar(4 * cells, cells, cells))
                    : arap::readMesh(path);
    if (!mesh) {
      std::fprintf(stderr, "error: %s\n", mesh.error().message.c_str());
      return 2;
    }
    const arap::Scenario bend = arap::makeBendScenario(mesh.value());
    const arap::ArapModel model =
        arap::buildModel(std::move(mesh.value()), arap::WeightType::CotanClamped, energyType);
    auto gpu = engine::GpuLocalStep::create(*context.value(), model);
    if (!gpu) {
      std::fprintf(stderr, "error: %s\n", gpu.error().message.c_str());
      return 2;
    }
    auto cpu = arap::makeCpuLocalStep(model);

    // A pose with turns everywhere: the positions after a few CPU iterations of the bend.
    auto system =
        arap::System::build(model, bend.constraints.constrainedMask(model.rest.vertexCount()));
    if (!system) {
      std::fprintf(stderr, "error: %s\n", system.error().message.c_str());
      return 2;
    }
    arap::DeformerOptions plain;
    plain.acceleration = arap::Acceleration::None;
    arap::Deformer warm(model, *cpu, plain);
    warm.setSystem(system.value(), bend.constraints);
    // Two consecutive iterations' poses, fitted in turn: each fit is warm-started from
    // rotations one iteration away, as in a deformation.
    warm.run(3, 0);
    const arap::Positions poseA = warm.positions();
    warm.run(1, 0);
    const arap::Positions poseB = warm.positions();
    auto pose = [&](int r) -> const arap::Positions& { return r % 2 ? poseB : poseA; };

    arap::Positions rhs;
    arap::Rotations rot;
    double energy = 0;
    std::vector<engine::GpuLocalStepTimings> phases;
    // Interleaved, so that both backends see the same load on a shared machine; each step
    // object still gets the two poses in turn (its own count of calls picks the pose).
    int gpuCalls = 0, cpuCalls = 0;
    const std::vector<Timing> timed =
        timeInterleaved(reps, {[&] { gpu.value()->fit(pose(gpuCalls++), {&rhs}); },
                               [&] {
                                 gpu.value()->fit(pose(gpuCalls++), {&rhs, nullptr, &energy});
                               },
                               [&] { cpu->fit(pose(cpuCalls++), {&rhs}); },
                               [&] {
                                 cpu->fit(pose(cpuCalls++), {&rhs, nullptr, &energy});
                               }});
    const Timing &gpuMs = timed[0], &gpuEnergyMs = timed[1], &cpuMs = timed[2],
                 &cpuEnergyMs = timed[3];
    // The phases in fits of their own: timing each costs the fit on some devices (lavapipe).
    gpu.value()->setPhaseTimings(true);
    for (int r = 0; r < reps; ++r) {
      gpu.value()->fit(pose(gpuCalls++), {&rhs, nullptr, &energy});
      phases.push_back(gpu.value()->lastTimings());
    }
    gpu.value()->setPhaseTimings(false);
    int scalarCalls = 0;
    const Timing scalarMs = timeInterleaved(
        std::max(3, reps / 4), {[&] { scalarLocalStep(model, pose(scalarCalls++), rot, rhs); }})[0];

    auto phase = [&](double engine::GpuLocalStepTimings::*field) {
      std::vector<double> v;
      for (const auto& p : phases) v.push_back(p.*field);
      return median(v);
    };
    using T = engine::GpuLocalStepTimings;
    nlohmann::json m;
    const bool generated = path == "tube" || path == "tet bar";
    m["mesh"] = generated ? path : std::filesystem::path(path).filename().string();
    m["vertices"] = model.rest.vertexCount();
    m["faces"] = model.rest.faceCount();
    m["tetrahedra"] = model.rest.tetCount();
    m["rotations"] = model.rotationCount();
    m["local_step_ms"] = {{"gpu", gpuMs.wallMs},
                          {"gpu_with_energy", gpuEnergyMs.wallMs},
                          {"cpu", cpuMs.wallMs},
                          {"cpu_with_energy", cpuEnergyMs.wallMs},
                          {"scalar_single_thread", scalarMs.wallMs}};
    m["local_step_process_cpu_ms"] = {{"gpu", gpuMs.cpuMs},
                                      {"gpu_with_energy", gpuEnergyMs.cpuMs},
                                      {"cpu", cpuMs.cpuMs},
                                      {"cpu_with_energy", cpuEnergyMs.cpuMs},
                                      {"scalar_single_thread", scalarMs.cpuMs}};
    m["gpu_phases_ms"] = {{"gpu", phase(&T::gpuMs)},
                          {"convert_in", phase(&T::convertInMs)},
                          {"upload", phase(&T::uploadMs)},
                          {"rotations_and_energy", phase(&T::rotationsMs)},
                          {"rhs", phase(&T::rhsMs)},
                          {"download", phase(&T::downloadMs)},
                          {"convert_out", phase(&T::convertOutMs)},
                          {"total", phase(&T::totalMs)}};
    // Quality beside time: how many vertices the warm-started Newton fit left to the robust one.
    m["gpu_fallback_vertices"] = phases.empty() ? 0u : phases.back().fallbackVertices;
    m["speedup_gpu_vs_scalar"] = scalarMs.wallMs / gpuMs.wallMs;
    m["speedup_gpu_vs_cpu"] = cpuMs.wallMs / gpuMs.wallMs;
    m["factorize_ms"] = system.value()->factorizeMs();
    m["solver"] = system.value()->solverName();
    m["iteration"] =
        iterations(model, *gpu.value(), *cpu, system.value(), bend.constraints, iterationCount);
    out["meshes"].push_back(m);
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}

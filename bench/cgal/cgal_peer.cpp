// cgal_peer MESH... [--iterations N] [--weights NAME] [--factorizations K] [--check]: arap
// against CGAL's Surface_mesh_deformation (ORIGINAL_ARAP, its default sparse LU) on the bend
// rule of `arap bench`, with the same weights, in one process. Per mesh it times CGAL's
// factorization (preprocess) and N iterations (default 1000), takes CGAL's energy after them
// with arap's own definition (arap::arapEnergy on CGAL's positions), then times arap's cold
// factorization (ordering included), its accelerated run (Anderson, CPU local step) until its
// energy is at or below CGAL's, counted from the factorization, and its plain iteration. Prints
// JSON on stdout and one summary line per mesh on stderr.
//
// --check also continues CGAL to --check-iterations (default 2000) and runs arap to convergence,
// and reports the RMS distance between the two over the free vertices, as a fraction of the
// bounding-box diagonal (`converged_rms_over_diagonal`): both solve the same problem when it is
// far below 1e-6. Use it on a small mesh; CGAL's iterations take ~11 ms each at 12k vertices.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "arap/deformer.hpp"
#include "arap/file_io.hpp"
#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/system.hpp"
#include "cgal_deformation.hpp"

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kPlainIterations = 20;       // plain arap iterations whose median is reported
constexpr double kCheckTolerance = 1e-10;  // arap's stopping rule for the converged result
constexpr int kCheckLimit = 20000;

struct Args {
  std::vector<std::string> meshes;
  int iterations = 1000;
  int factorizations = 3;
  std::string weights = "cotan_clamped";
  bool check = false;
  int checkIterations = 2000;
  std::string output;
};

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// CPU time of the whole process, all threads, in milliseconds: beside wall time it shows how much
// a loaded machine stretched a single-threaded phase.
double processCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// The 1-minute load average (Linux), or -1 where it cannot be read.
double loadAverage() {
  std::ifstream in("/proc/loadavg");
  double load = -1;
  in >> load;
  return in ? load : -1;
}

// RMS over the free vertices of ‖a_i − b_i‖, divided by the rest pose's bounding-box diagonal.
double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b,
                       const std::vector<std::uint32_t>& freeVertices, double diagonal) {
  double sum = 0;
  for (const std::uint32_t v : freeVertices) sum += (a.row(v) - b.row(v)).squaredNorm();
  const double n = static_cast<double>(std::max<std::size_t>(1, freeVertices.size()));
  return std::sqrt(sum / n) / diagonal;
}

struct CgalFigures {
  double factorizeMs = 0;
  std::vector<double> iterationMs;
  double iterationsMs = 0;
  double iterationsCpuMs = 0;
  double energy = 0;
  arap::Positions checkPositions;  // after args.checkIterations (--check only)
};

arap::Result<CgalFigures> runCgal(const std::string& name, const arap::ArapModel& model,
                                  const arap::Constraints& constraints, const Args& args) {
  CgalFigures out;
  std::vector<double> factorizeMs;
  std::unique_ptr<cgal_peer::CgalDeformation> cgal;
  for (int k = 0; k < args.factorizations; ++k) {
    auto made = cgal_peer::CgalDeformation::create(model, constraints);
    if (!made) return arap::makeError(name + ": " + made.error().message);
    cgal = std::move(*made);
    const auto t = Clock::now();
    if (!cgal->preprocess()) return arap::makeError(name + ": CGAL's factorization failed");
    factorizeMs.push_back(msSince(t));
  }
  out.factorizeMs = median(factorizeMs);
  std::fprintf(stderr, "%s: CGAL factorization %.0f ms; iterating\n", name.c_str(),
               out.factorizeMs);

  // One deform(1, 0) call per iteration, so each is timed; besides the iteration it only checks
  // that nothing needs preprocessing and copies the positions into the mesh.
  const int report = std::max(1, args.iterations / 10);
  const double cpuStart = processCpuMs();
  for (int k = 0; k < args.iterations; ++k) {
    const auto t = Clock::now();
    cgal->iterate(1);
    out.iterationMs.push_back(msSince(t));
    out.iterationsMs += out.iterationMs.back();
    if ((k + 1) % report == 0 && k + 1 < args.iterations)
      std::fprintf(stderr, "%s: CGAL %d/%d iterations, %.1f s\n", name.c_str(), k + 1,
                   args.iterations, 1e-3 * out.iterationsMs);
  }
  out.iterationsCpuMs = processCpuMs() - cpuStart;
  out.energy = arap::arapEnergy(model, cgal->positions());
  if (args.check) {
    if (args.checkIterations > args.iterations)
      cgal->iterate(static_cast<unsigned>(args.checkIterations - args.iterations));
    out.checkPositions = cgal->positions();
  }
  return out;
}

struct ArapFigures {
  double factorizeMs = 0;
  std::shared_ptr<const arap::System> system;
  double iterationMs = 0;
  double acceleratedIterationMs = 0;
  nlohmann::json toGoal = nullptr;  // ms and iterations until the energy reached the goal
  double lastEnergy = 0;            // of the accelerated run, where it stopped
};

arap::Result<ArapFigures> runArap(const std::string& name, const arap::ArapModel& model,
                                  const arap::Constraints& constraints, double goal,
                                  const Args& args) {
  ArapFigures out;
  const auto mask = constraints.constrainedMask(model.rest.vertexCount());
  std::vector<double> factorizeMs;
  for (int k = 0; k < args.factorizations; ++k) {
    const auto t = Clock::now();
    auto built = arap::System::build(model, mask);  // cold: the ordering is computed inside
    factorizeMs.push_back(msSince(t));
    if (!built) return arap::makeError(name + ": " + built.error().message);
    out.system = std::move(*built);
  }
  out.factorizeMs = median(factorizeMs);
  auto local = arap::makeCpuLocalStep(model);

  {  // Accelerated, as `arap bench` runs it, until CGAL's energy is reached.
    arap::Deformer deformer(model, *local, arap::DeformerOptions{});  // the default accelerator
    const int limit = std::max(2 * args.iterations, 50);
    std::vector<double> iterationMs;
    const auto t = Clock::now();
    deformer.setSystem(out.system, constraints);
    for (int k = 0; k < limit; ++k) {
      const auto s = deformer.iterate();
      iterationMs.push_back(s.ms);
      out.lastEnergy = s.energy;
      if (s.energy <= goal) {
        out.toGoal = {{"ms", out.factorizeMs + msSince(t)}, {"iterations", k + 1}};
        break;
      }
    }
    out.acceleratedIterationMs = median(iterationMs);
  }
  {  // Plain iterations from the rest pose.
    arap::Deformer deformer(model, *local, {.acceleration = arap::Acceleration::None});
    deformer.setSystem(out.system, constraints);
    std::vector<double> iterationMs;
    for (int k = 0; k < kPlainIterations; ++k) iterationMs.push_back(deformer.iterate().ms);
    out.iterationMs = median(iterationMs);
  }
  return out;
}

// Both converged: CGAL after args.checkIterations, arap under a tight stopping rule.
nlohmann::json checkAgreement(const arap::ArapModel& model, const arap::Constraints& constraints,
                              const ArapFigures& arapRun, const CgalFigures& cgalRun,
                              const Args& args) {
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer deformer(model, *local, arap::DeformerOptions{});  // the default accelerator
  deformer.setSystem(arapRun.system, constraints);
  const auto stats = deformer.run(kCheckLimit, kCheckTolerance);
  const double diagonal = arap::boundingBoxDiagonal(model.rest.positions);
  const double cgalEnergy = arap::arapEnergy(model, cgalRun.checkPositions);
  return {
      {"cgal_iterations", std::max(args.checkIterations, args.iterations)},
      {"cgal_energy", cgalEnergy},
      {"arap_iterations", stats.size()},
      {"arap_converged", deformer.converged()},
      {"arap_tolerance", kCheckTolerance},
      {"arap_energy", deformer.energy()},
      {"converged_rms_over_diagonal", rmsOverDiagonal(cgalRun.checkPositions, deformer.positions(),
                                                      arapRun.system->freeVertices(), diagonal)}};
}

double ratio(double a, double b) {
  return b > 0 ? a / b : std::numeric_limits<double>::quiet_NaN();
}

arap::Result<nlohmann::json> benchOne(const std::string& path, arap::WeightType weights,
                                      const Args& args) {
  auto mesh = arap::readMesh(path);
  if (!mesh) return mesh.error();
  const double loadStart = loadAverage();
  const arap::Scenario bend = arap::makeBendScenario(*mesh);
  const arap::ArapModel model =
      arap::buildModel(std::move(*mesh), weights, arap::EnergyType::Spokes);

  auto cgal = runCgal(path, model, bend.constraints, args);
  if (!cgal) return cgal.error();
  auto ours = runArap(path, model, bend.constraints, cgal->energy, args);
  if (!ours) return ours.error();

  const std::string n = std::to_string(args.iterations);
  const double cgalToEnergyMs = cgal->factorizeMs + cgal->iterationsMs;
  const double oursToEnergyMs = ours->toGoal.is_null() ? std::numeric_limits<double>::quiet_NaN()
                                                       : ours->toGoal["ms"].get<double>();
  nlohmann::json out = {
      {"mesh", path},
      {"vertices", model.rest.vertexCount()},
      {"faces", model.rest.faceCount()},
      {"free_vertices", ours->system->freeCount()},
      {"weights", std::string(arap::toString(weights))},
      {"threads", std::thread::hardware_concurrency()},
      {"cgal",
       {{"solver", "Eigen::SparseLU (COLAMD), CGAL's default"},
        {"factorize_ms", cgal->factorizeMs},
        {"iteration_ms", median(cgal->iterationMs)},
        {"iterations", args.iterations},
        {"iterations_" + n + "_ms", cgal->iterationsMs},
        {"iterations_" + n + "_cpu_ms", cgal->iterationsCpuMs},
        {"energy_" + n, cgal->energy}}},
      {"arap",
       {{"solver", ours->system->solverName()},
        {"ordering", ours->system->orderingName()},
        {"factorize_ms", ours->factorizeMs},
        {"iteration_ms", ours->iterationMs},
        {"accelerated_iteration_ms", ours->acceleratedIterationMs},
        {"to_cgal_energy_ms", ours->toGoal.is_null() ? nlohmann::json() : ours->toGoal["ms"]},
        {"to_cgal_energy_iterations",
         ours->toGoal.is_null() ? nlohmann::json() : ours->toGoal["iterations"]},
        {"last_energy", ours->lastEnergy}}},
      {"speedup",
       {{"to_cgal_energy", ratio(cgalToEnergyMs, oursToEnergyMs)},
        {"iteration", ratio(median(cgal->iterationMs), ours->iterationMs)},
        {"accelerated_iteration", ratio(median(cgal->iterationMs), ours->acceleratedIterationMs)},
        {"factorize", ratio(cgal->factorizeMs, ours->factorizeMs)}}}};
  if (args.check) out["check"] = checkAgreement(model, bend.constraints, *ours, *cgal, args);
  out["load_average_1min"] = {{"start", loadStart}, {"end", loadAverage()}};

  std::fprintf(stderr,
               "%s (%zu vertices): CGAL factorize %.0f ms, iteration %.2f ms, %d iterations "
               "%.2f s, E %.9g | arap factorize %.1f ms, iteration %.2f ms, to CGAL's E %.0f "
               "ms (%s it.) | speedups: to E %.1fx, iteration %.1fx, factorize %.1fx\n",
               path.c_str(), model.rest.vertexCount(), cgal->factorizeMs, median(cgal->iterationMs),
               args.iterations, 1e-3 * cgal->iterationsMs, cgal->energy, ours->factorizeMs,
               ours->iterationMs, oursToEnergyMs,
               ours->toGoal.is_null() ? "-" : ours->toGoal["iterations"].dump().c_str(),
               ratio(cgalToEnergyMs, oursToEnergyMs),
               ratio(median(cgal->iterationMs), ours->iterationMs),
               ratio(cgal->factorizeMs, ours->factorizeMs));
  if (args.check)
    std::fprintf(stderr, "%s: converged_rms_over_diagonal %.3g\n", path.c_str(),
                 out["check"]["converged_rms_over_diagonal"].get<double>());
  return out;
}

int badInput(const std::string& message) {
  std::fprintf(stderr, "cgal_peer: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  CLI::App app{"arap against CGAL's Surface_mesh_deformation on the bend rule of `arap bench`"};
  app.add_option("meshes", args.meshes, "meshes to compare on")->required();
  app.add_option("--iterations", args.iterations, "CGAL iterations whose energy arap must reach")
      ->check(CLI::PositiveNumber);
  app.add_option("--factorizations", args.factorizations,
                 "factorizations to time (median), for each library")
      ->check(CLI::PositiveNumber);
  app.add_option("--weights", args.weights, "cotan, cotan_clamped or uniform");
  app.add_flag("--check", args.check,
               "also compare the converged results (RMS distance over the diagonal)");
  app.add_option("--check-iterations", args.checkIterations, "CGAL iterations for --check")
      ->check(CLI::PositiveNumber);
  app.add_option("-o,--output", args.output, "also write the JSON here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const auto weights = arap::parseWeightType(args.weights);
  if (!weights) return badInput("unknown weights '" + args.weights + "'");

  nlohmann::json out = nlohmann::json::array();
  for (const auto& path : args.meshes) {
    auto r = benchOne(path, *weights, args);
    if (!r) return badInput(r.error().message);
    out.push_back(std::move(*r));
  }
  const std::string text = out.dump(2) + "\n";
  if (!args.output.empty()) {
    if (auto w = arap::writeFileAtomically(args.output, text); !w)
      return badInput(w.error().message);
  }
  std::cout << text;
  return 0;
}

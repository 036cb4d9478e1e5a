// A drag without the editor: converge with the scenario's handles part of the way to their
// targets, move them the rest of the way in frames of a few iterations each (along a loop, as a
// hand does), release, and iterate to convergence. Prints how far the pose is from where it
// converges at the release and after so many iterations, and the time the iterations took: what
// a drag leaves on screen, and how fast the editor's solver gets to the pose it will show.
//
//   drag_follow ../shared/scenarios/cactus_highres.json --mesh-root ../shared --per-frame 3
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "arap/deformer.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/model.hpp"
#include "arap/scenario.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 1;
}

// The handles' transforms a fraction `a` of the way from rest, with a loop of `loop` times the
// translation's length (shrinking to nothing at a = 1) in a plane through the translation.
arap::Constraints along(const arap::Constraints& full, double a, double loop, double turns) {
  arap::Constraints c = full;
  for (auto& h : c.handles) {
    const Eigen::Vector3d t = h.transform.translate;
    const Eigen::Vector3d u =
        t.norm() > 0 ? Eigen::Vector3d(t.normalized()) : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d v = u.unitOrthogonal();
    const double theta = 2 * std::numbers::pi * turns * a;
    h.transform.translate =
        a * t + loop * t.norm() * (1 - a) * (std::sin(theta) * u + (1 - std::cos(theta)) * v);
    h.transform.degrees *= a;
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"A drag's pose against the converged one, after the release"};
  std::string scenarioPath, meshRoot, accel = "lbfgs";
  int perFrame = 3, frames = 150;
  double start = 0.5;
  app.add_option("scenario", scenarioPath, "scenario file (JSON) with at least one handle")
      ->required();
  app.add_option("--mesh-root", meshRoot, "folder the scenario's mesh path is relative to");
  app.add_option("--per-frame", perFrame, "iterations a frame of the drag (default 3)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--frames", frames, "frames the drag takes (default 150)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--start", start,
                 "where the drag starts, as a fraction of the handles' transforms (default 0.5); "
                 "the solve converges there first")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--accel", accel, "acceleration: lbfgs (default), anderson or none");
  CLI11_PARSE(app, argc, argv);

  const auto acceleration = arap::parseAcceleration(accel);
  if (!acceleration) return fail("--accel must be lbfgs, anderson or none");
  auto scenario = arap::loadScenario(scenarioPath);
  if (!scenario) return fail(scenario.error().message);
  if (scenario->constraints.handles.empty())
    return fail(scenarioPath + ": the scenario has no handle to drag");
  auto meshPath = arap::resolveMeshPath(*scenario, scenarioPath, meshRoot);
  if (!meshPath) return fail(meshPath.error().message);
  auto mesh = arap::readMesh(*meshPath);
  if (!mesh) return fail(mesh.error().message);
  const arap::ArapModel model = arap::buildModel(*mesh, scenario->weights, scenario->energy);
  const double diagonal = arap::boundingBoxDiagonal(model.rest.positions);
  auto local = arap::makeCpuLocalStep(model);
  arap::Deformer deformer(model, *local, {.acceleration = *acceleration});

  const arap::Constraints& full = scenario->constraints;
  const double loop = 1.0 / 3, turns = 3;
  if (auto set = deformer.setConstraints(along(full, start, loop, turns)); !set)
    return fail(set.error().message);
  deformer.run(1000000);

  int accelerated = 0;
  auto begin = Clock::now();
  for (int f = 1; f <= frames; ++f) {
    deformer.setTargets(along(full, start + (1 - start) * f / frames, loop, turns));
    for (int k = 0; k < perFrame; ++k) accelerated += deformer.iterate().accelerated;
  }
  const double dragMs = msSince(begin);

  // Poses at these iteration counts after the release, compared with the converged one below.
  const std::vector<int> checkpoints = {0, 10, 20, 40, 80, 160, 320, 640};
  struct Checkpoint {
    int iterations;
    double ms;
    arap::Positions pose;
  };
  std::vector<Checkpoint> poses;
  int done = 0, acceleratedAfter = 0;
  begin = Clock::now();
  for (int k : checkpoints) {
    for (; done < k && !deformer.converged(); ++done)
      acceleratedAfter += deformer.iterate().accelerated;
    if (done < k) break;  // converged first
    poses.push_back({k, msSince(begin), deformer.positions()});
  }
  for (; !deformer.converged(); ++done) acceleratedAfter += deformer.iterate().accelerated;
  const double releaseMs = msSince(begin);

  std::printf(
      "%s: %lld vertices, %s; drag of %d frames x %d iterations from %.2f of the way: "
      "%d of %d iterations accelerated, %.0f ms\n",
      scenario->name.c_str(), static_cast<long long>(model.rest.positions.rows()),
      std::string(arap::toString(*acceleration)).c_str(), frames, perFrame, start, accelerated,
      frames * perFrame, dragMs);
  std::printf(
      "after the release: iterations, ms, largest distance to the converged pose "
      "(over the diagonal)\n");
  for (const Checkpoint& c : poses) {
    const double largest =
        std::sqrt((c.pose - deformer.positions()).rowwise().squaredNorm().maxCoeff());
    std::printf("  %5d  %8.0f  %.2e\n", c.iterations, c.ms, largest / diagonal);
  }
  std::printf("converged after %d iterations (%d accelerated), %.0f ms\n", done, acceleratedAfter,
              releaseMs);
  return 0;
}

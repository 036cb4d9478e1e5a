#pragma once
// Loading a scenario (or a bare mesh) and deforming it: shared by `deform`, `render` and `bench`.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "arap/deformer.hpp"
#include "arap/mesh.hpp"
#include "arap/model.hpp"
#include "arap/multires.hpp"
#include "arap/scenario.hpp"
#include "backend.hpp"

namespace app {

/// Iterations of a run to convergence before it gives up (reported as not converged).
inline constexpr int kMaxIterations = 100000;

struct DeformOptions {
  std::filesystem::path scenarioPath;
  std::filesystem::path meshRoot;              // empty: the scenario's folder, then its parent
  int iterations = -1;                         // < 0: until converged (at most kMaxIterations)
  double tolerance = arap::kDefaultTolerance;  // see arap/convergence.hpp; 0: never converged
  arap::Acceleration acceleration = arap::Acceleration::Lbfgs;
  int accelWindow = 5;
  Backend backend = Backend::Auto;
  std::string deviceName;
  bool progress = true;  // a line on stderr per iteration once the run passes one second
  // Start the fine solve from the coarse levels' pose (arap/multires.hpp): auto from
  // arap::kMultiresAutoVertices vertices, except with L-BFGS (arap::multiresAutoDeclines).
  arap::MultiresMode multires = arap::MultiresMode::Auto;
  arap::SolverOptions solver;  // the factorization's thread budget (0: the machine's cores)
};

struct DeformResult {
  arap::Scenario scenario;
  std::filesystem::path meshPath;
  std::unique_ptr<arap::ArapModel> model;
  std::string backend;   // "cpu" or "gpu": the step that ended the solve
  std::string fallback;  // why the GPU step gave way to the CPU mid-run; empty when it did not
  // Set when the GPU's float step reached its round-off before the tolerance and the CPU step
  // finished the solve in double (arap::SessionSnapshot::polish); empty otherwise.
  std::string polish;
  // Lines for stderr about how the run went (the backend chosen, a fallback or polish, the
  // multiresolution start), for the caller to print once it has succeeded.
  std::vector<std::string> notes;
  std::string solver;
  double factorizeMs = 0;
  std::string ordering;
  arap::Acceleration acceleration = arap::Acceleration::Lbfgs;
  int accelWindow = 5;
  double tolerance = 0;
  bool converged = false;
  std::size_t freeVertices = 0;
  std::vector<arap::IterationStats> iterations;
  // The multiresolution start: one entry per level, coarsest first, the fine level last
  // (its iterations are `iterations`). Empty when it was not used; multiresReason says why
  // it was or was not.
  std::vector<arap::MultiresLevelStats> multires;
  std::string multiresReason;
  double energy = 0;         // final, rotations refit
  arap::Positions deformed;  // #V by 3
};

/// Loads, validates and deforms. Every failure is bad input (exit 2) except where noted in the
/// message.
arap::Result<DeformResult> deformScenario(const DeformOptions& options);

/// Parses cpu|gpu|auto.
arap::Result<Backend> parseBackend(const std::string& name);

}  // namespace app

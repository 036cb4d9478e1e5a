#pragma once
// The Python module's solver: a precompute / solve split over the library's solving session,
// the one `arap deform` and the editor drive. Construction builds the model (topology, weights)
// and the local step; the first solve, and the first after the constrained set changed, factors
// the system; a solve with new targets only reuses the factor. No Python here: the binding
// releases the interpreter around these calls and passes a callback that checks for Ctrl+C.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/deformer.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"
#include "arap/system.hpp"
#include "backend.hpp"
#include "deform_report.hpp"

namespace pyarap {

struct SolverSetup {
  arap::Mesh mesh;  // validated by the caller: faces, indices in range, finite coordinates
  arap::WeightType weights = arap::WeightType::Cotan;
  arap::EnergyType energy = arap::EnergyType::Spokes;
  double srAlpha = arap::kDefaultSrAlpha;
  int dimension = 3;  // 2: a planar mesh solved in its plane (rotations about z)
  app::Backend backend = app::Backend::Auto;
  std::string device;
};

struct SolveSettings {
  double tolerance = arap::kDefaultTolerance;  // ≤ 0: never converged, every iteration runs
  int maxIterations = -1;                      // < 0: until converged (app::kMaxIterations)
  arap::Acceleration acceleration = arap::Acceleration::Lbfgs;
  int window = 5;
};

/// What a finished solve leaves readable.
struct SolveResult {
  arap::Positions pose;  // #V by 3
  double energy = 0;     // final, computed in double on the CPU
  bool converged = false;
  std::vector<arap::IterationStats> iterations;
  bool refactored = false;  // this solve factored the system (first, or constrained set changed)
  double factorizeMs = 0;   // that factorization's time (the ordering included when made then)
  double solveMs = 0;       // the whole call
  std::string backend;      // "cpu" or "gpu": the local step that ended the solve
  std::string fallback;     // why the GPU step gave way to the CPU; empty when it did not
};

class Solver {
 public:
  /// Builds the model and chooses the local step (`backend`, as `--backend` does).
  static arap::Result<std::unique_ptr<Solver>> create(SolverSetup setup);

  /// The fixed vertices and the handle groups. The factor is rebuilt at the next solve only
  /// when the set of constrained vertices differs from the factored one. Fails on an index out
  /// of range, leaving the constraints as they were.
  arap::Result<void> setConstraints(std::vector<std::uint32_t> fixed,
                                    std::vector<std::vector<std::uint32_t>> groups);

  /// Deforms with one transform per handle group, from `initial` (#V by 3) or, when null, from
  /// the rest pose with the targets pasted in (as `arap deform`). `interrupted` is called a few
  /// times a second while the solve runs; when it returns true the solve stops after its
  /// current iteration and `stopped` is set (the solver stays usable). One solve at a time per
  /// solver: a second caller waits.
  arap::Result<SolveResult> solve(const std::vector<arap::RigidTransform>& targets,
                                  const arap::Positions* initial, const SolveSettings& settings,
                                  const std::function<bool()>& interrupted, bool& stopped);

  const arap::ArapModel& model() const { return *model_; }
  std::size_t groupCount() const { return groups_.size(); }
  const std::vector<std::uint32_t>& fixed() const { return fixed_; }
  const std::vector<std::vector<std::uint32_t>>& groups() const { return groups_; }
  /// Factorizations so far (the first one included).
  int factorizations() const { return factorizations_; }
  /// Of the last factored system; empty before the first solve.
  std::size_t freeVertices() const;
  std::string solverName() const;
  std::string orderingName() const;
  double lastFactorizeMs() const { return lastFactorizeMs_; }
  std::string localStepName() const;
  std::string backendReason() const { return reason_; }

  /// The report `arap deform --report` writes, for a finished solve.
  app::DeformReport report(const SolveResult& result, const SolveSettings& settings,
                           const std::string& scenarioName, const std::string& meshPath) const;

 private:
  Solver() = default;

  std::unique_ptr<arap::ArapModel> model_;
  std::unique_ptr<arap::LocalStep> local_;
  std::string backendName_;  // "cpu" or "gpu"
  std::string reason_;       // why auto took the CPU step
  std::vector<std::uint32_t> fixed_;
  std::vector<std::vector<std::uint32_t>> groups_;
  std::shared_ptr<const arap::System> system_;      // null: to be factored at the next solve
  std::shared_ptr<const arap::Ordering> ordering_;  // made at the first refactorization
  int factorizations_ = 0;
  double lastFactorizeMs_ = 0;
  mutable std::mutex mutex_;  // one solve (or change of constraints) at a time
};

}  // namespace pyarap

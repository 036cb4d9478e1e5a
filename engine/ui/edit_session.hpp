#pragma once
// The editing session without a window: the mesh's model, the local step, the solver driver,
// the edit (region and handles) with its undo stack, and loading and saving. EditorApp puts a
// window, a presenter and the tools around it; tests can drive it alone.
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "arap/constraints.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"
#include "engine/ui/edit_state.hpp"
#include "engine/ui/solver_driver.hpp"

namespace engine::ui {

/// A mesh or scenario file as read, before it replaces the session's.
struct Document {
  arap::Mesh mesh;
  arap::EnergyType energy = arap::EnergyType::Spokes;
  arap::WeightType weights = arap::WeightType::CotanClamped;  // for a bare mesh
  double srAlpha = arap::kDefaultSrAlpha;
  // 3, or 2 for a planar model, as arap::resolveDimension decided for this mesh.
  int dimension = 3;
  std::optional<arap::Constraints> constraints;  // a scenario's
  std::filesystem::path meshPath;                // absolute; "tube.obj" for the built-in tube
};

/// Reads a mesh (OBJ, PLY, OFF, STL, or a volume: .mesh, .node/.ele, .msh) or a scenario
/// (.json, its mesh found as resolveMeshPath says); empty `input`: the built-in tube. A mesh
/// without a triangle of non-zero area is an error (it would open to an empty view), and so is
/// a scenario whose dimension or energy does not suit its mesh (resolveDimension's message).
arap::Result<Document> readDocument(const std::filesystem::path& input,
                                    const std::filesystem::path& meshRoot);

class EditSession {
 public:
  /// Makes the local step of a model by backend name ("cpu", "gpu", "auto"); the GPU one is
  /// the window's business, so the caller supplies this.
  using StepFactory = std::function<arap::Result<std::unique_ptr<arap::LocalStep>>(
      const arap::ArapModel&, const std::string& backend)>;

  explicit EditSession(StepFactory factory);
  ~EditSession();
  EditSession(const EditSession&) = delete;
  EditSession& operator=(const EditSession&) = delete;

  /// Replaces the model, the edit and the solver with `doc`'s; the undo stack starts empty.
  /// Falls back to the CPU when the backend cannot be had (the message says so).
  arap::Result<void> open(Document doc, const std::string& backend);
  /// Rebuilds the model for other weights or energy, and the local step for another backend,
  /// keeping the edit, the pose and the dimension. An energy not defined on the mesh (sr_arap
  /// on a volume) is refused and nothing changes.
  arap::Result<void> configure(arap::EnergyType energy, arap::WeightType weights,
                               const std::string& backend);
  /// Drops the solver, the local step and the model (before what they use on a device goes).
  void close();
  bool loaded() const { return model_ != nullptr; }

  const arap::ArapModel& model() const { return *model_; }
  arap::LocalStep& localStep() { return *local_; }
  SolverDriver& solver() { return *solver_; }
  const SolverDriver& solver() const { return *solver_; }
  const arap::Positions& pose() const { return solver_->positions(); }
  EditState& state() { return state_; }
  const EditState& state() const { return state_; }
  const UndoStack& undoStack() const { return undo_; }

  /// state() changed during a gesture: the solver follows, no undo entry yet.
  void stateChanged();
  /// A finished edit (state() holds its result).
  void commit(const std::string& name, const EditState& before, const arap::Positions& poseBefore);
  /// The command taken back or done again (and its pose put back), or nullptr.
  const EditCommand* undo();
  const EditCommand* redo();
  /// No region, no handles (one undo entry), and the rest pose.
  void resetConstraints();

  arap::Result<void> saveMesh(const std::filesystem::path& path) const;
  /// The edit as a scenario; `markSaved`: the undo stack counts it as saved. Written without
  /// "iterations", so that `arap deform` solves it until its stopping rule says it is done, as
  /// the editor does.
  arap::Result<void> saveScenario(const std::filesystem::path& path, bool markSaved = true);

  const std::filesystem::path& meshPath() const { return meshPath_; }
  double srAlpha() const { return srAlpha_; }
  /// sr_arap's α for the next configure().
  void setSrAlpha(double alpha) { srAlpha_ = alpha; }
  /// restEdgeEnergy of the model: the scale of the energy readout.
  double restEnergy() const { return restEnergy_; }

 private:
  arap::Result<void> makeSolver(const std::string& backend);

  StepFactory factory_;
  // Declared in creation order: the solver uses the local step, both the model.
  std::unique_ptr<arap::ArapModel> model_;
  std::unique_ptr<arap::LocalStep> local_;
  std::unique_ptr<SolverDriver> solver_;
  EditState state_;
  UndoStack undo_;
  std::filesystem::path meshPath_;
  double srAlpha_ = arap::kDefaultSrAlpha;
  double restEnergy_ = 0;
};

}  // namespace engine::ui

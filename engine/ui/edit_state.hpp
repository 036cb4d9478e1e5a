#pragma once
// The editing state as plain data (region of interest, handle groups) and the undo stack of
// editing commands. Each command keeps the state and the pose before and after it, so undo
// puts back exactly what was there.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/mesh.hpp"

namespace engine::ui {

struct EditState {
  /// #V, 1 inside the region of interest (free), 0 outside (fixed). Empty: no region yet, so
  /// nothing is fixed.
  std::vector<std::uint8_t> region;
  std::vector<arap::HandleGroup> handles;
  int currentHandle = -1;  // group that C-picks add to; -1: the next pick starts one

  bool operator==(const EditState& other) const;
};

enum class RegionMode { Replace, Add, Subtract };

/// Combines a lasso's mask (#V) with the current region.
void applyRegion(EditState& state, std::span<const std::uint8_t> lasso, RegionMode mode);
/// Starts a new, empty handle group and makes it current (an empty current group is reused).
void newHandleGroup(EditState& state);
/// Adds vertices to the current group (making one when there is none), taking them out of the
/// other groups; groups left empty are removed. The group's pivot becomes its rest centroid when
/// it has not been rotated.
void addToCurrentHandle(EditState& state, std::span<const std::uint32_t> vertices,
                        const arap::Positions& rest);
/// Takes vertices out of whichever groups hold them; groups left empty are removed (the current
/// index follows its group, or becomes -1 when that one goes). Pivots as for addToCurrentHandle.
void removeFromHandles(EditState& state, std::span<const std::uint32_t> vertices,
                       const arap::Positions& rest);
/// Index of the group holding `vertex`, or -1.
int handleOf(const EditState& state, std::uint32_t vertex);

/// Constraints for the solver: fixed = outside the region and in no handle; the non-empty
/// handle groups with their transforms.
arap::Constraints toConstraints(const EditState& state, std::size_t vertexCount);
/// The inverse for a loaded scenario: region = not fixed (no region when nothing is fixed).
EditState fromConstraints(const arap::Constraints& constraints, std::size_t vertexCount);

struct EditCommand {
  std::string name;  // "lasso", "pick handle", "move handle", ...
  EditState before;
  EditState after;
  arap::Positions poseBefore;  // #V by 3
  arap::Positions poseAfter;
};

class UndoStack {
 public:
  /// Records a command done; drops the redo branch.
  void push(EditCommand command);
  /// The command to take back (and moves the cursor), or nullptr when there is none.
  const EditCommand* undo();
  /// The command to do again, or nullptr.
  const EditCommand* redo();
  bool canUndo() const { return cursor_ > 0; }
  bool canRedo() const { return cursor_ < commands_.size(); }
  std::size_t size() const { return commands_.size(); }
  std::size_t position() const { return cursor_; }
  /// Name of the command undo would take back; empty when none.
  std::string undoName() const;
  void clear();
  /// Unsaved changes: the cursor differs from where it was at the last markSaved().
  void markSaved() { saved_ = cursor_; }
  bool dirty() const { return !saved_ || *saved_ != cursor_; }

 private:
  std::vector<EditCommand> commands_;
  std::size_t cursor_ = 0;  // commands_[0, cursor_) are done
  std::optional<std::size_t> saved_ = std::size_t(0);
};

}  // namespace engine::ui

#include "engine/ui/edit_state.hpp"

#include <algorithm>
#include <cassert>

namespace engine::ui {

namespace {

bool sameTransform(const arap::RigidTransform& a, const arap::RigidTransform& b) {
  return a.translate == b.translate && a.axis == b.axis && a.degrees == b.degrees &&
         a.pivot == b.pivot;
}

void updatePivot(arap::HandleGroup& group, const arap::Positions& rest) {
  if (group.transform.degrees != 0.0 || group.vertices.empty()) return;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (auto v : group.vertices) sum += rest.row(v).transpose();
  group.transform.pivot = sum / double(group.vertices.size());
}

}  // namespace

bool EditState::operator==(const EditState& other) const {
  if (region != other.region || currentHandle != other.currentHandle ||
      handles.size() != other.handles.size())
    return false;
  for (std::size_t i = 0; i < handles.size(); ++i)
    if (handles[i].vertices != other.handles[i].vertices ||
        !sameTransform(handles[i].transform, other.handles[i].transform))
      return false;
  return true;
}

void applyRegion(EditState& state, std::span<const std::uint8_t> lasso, RegionMode mode) {
  if (state.region.size() != lasso.size()) state.region.assign(lasso.size(), 0);
  for (std::size_t v = 0; v < lasso.size(); ++v) {
    switch (mode) {
      case RegionMode::Replace:
        state.region[v] = lasso[v];
        break;
      case RegionMode::Add:
        state.region[v] = state.region[v] || lasso[v];
        break;
      case RegionMode::Subtract:
        state.region[v] = state.region[v] && !lasso[v];
        break;
    }
  }
}

void newHandleGroup(EditState& state) {
  const bool currentEmpty = state.currentHandle >= 0 &&
                            state.currentHandle < int(state.handles.size()) &&
                            state.handles[std::size_t(state.currentHandle)].vertices.empty();
  if (currentEmpty) return;
  state.handles.push_back({});
  state.currentHandle = int(state.handles.size()) - 1;
}

void addToCurrentHandle(EditState& state, std::span<const std::uint32_t> vertices,
                        const arap::Positions& rest) {
  if (vertices.empty()) return;
  if (state.currentHandle < 0 || state.currentHandle >= int(state.handles.size())) {
    state.handles.push_back({});
    state.currentHandle = int(state.handles.size()) - 1;
  }
  std::vector<std::uint32_t> added(vertices.begin(), vertices.end());
  std::sort(added.begin(), added.end());
  added.erase(std::unique(added.begin(), added.end()), added.end());
  for (std::size_t g = 0; g < state.handles.size(); ++g) {
    if (int(g) == state.currentHandle) continue;
    auto& ids = state.handles[g].vertices;
    std::erase_if(
        ids, [&](std::uint32_t v) { return std::binary_search(added.begin(), added.end(), v); });
  }
  auto& group = state.handles[std::size_t(state.currentHandle)];
  std::vector<std::uint32_t> merged;
  std::set_union(group.vertices.begin(), group.vertices.end(), added.begin(), added.end(),
                 std::back_inserter(merged));
  group.vertices = std::move(merged);
  updatePivot(group, rest);
  // Groups emptied by the move go away; keep the current index pointing at the same group.
  for (int g = int(state.handles.size()) - 1; g >= 0; --g) {
    if (!state.handles[std::size_t(g)].vertices.empty()) continue;
    state.handles.erase(state.handles.begin() + g);
    if (g < state.currentHandle) --state.currentHandle;
  }
}

void removeFromHandles(EditState& state, std::span<const std::uint32_t> vertices,
                       const arap::Positions& rest) {
  if (vertices.empty()) return;
  std::vector<std::uint32_t> removed(vertices.begin(), vertices.end());
  std::sort(removed.begin(), removed.end());
  for (int g = int(state.handles.size()) - 1; g >= 0; --g) {
    auto& group = state.handles[std::size_t(g)];
    const std::size_t before = group.vertices.size();
    std::erase_if(group.vertices, [&](std::uint32_t v) {
      return std::binary_search(removed.begin(), removed.end(), v);
    });
    if (group.vertices.size() == before) continue;
    if (!group.vertices.empty()) {
      updatePivot(group, rest);
      continue;
    }
    state.handles.erase(state.handles.begin() + g);
    if (g == state.currentHandle)
      state.currentHandle = -1;
    else if (g < state.currentHandle)
      --state.currentHandle;
  }
}

int handleOf(const EditState& state, std::uint32_t vertex) {
  for (std::size_t g = 0; g < state.handles.size(); ++g)
    if (std::binary_search(state.handles[g].vertices.begin(), state.handles[g].vertices.end(),
                           vertex))
      return int(g);
  return -1;
}

arap::Constraints toConstraints(const EditState& state, std::size_t vertexCount) {
  arap::Constraints c;
  std::vector<std::uint8_t> inHandle(vertexCount, 0);
  for (const auto& h : state.handles) {
    if (h.vertices.empty()) continue;
    c.handles.push_back(h);
    for (auto v : h.vertices) inHandle[v] = 1;
  }
  if (state.region.size() == vertexCount)
    for (std::size_t v = 0; v < vertexCount; ++v)
      if (!state.region[v] && !inHandle[v]) c.fixed.push_back(std::uint32_t(v));
  return c;
}

EditState fromConstraints(const arap::Constraints& constraints, std::size_t vertexCount) {
  EditState state;
  if (!constraints.fixed.empty()) {
    state.region.assign(vertexCount, 1);
    for (auto v : constraints.fixed)
      if (v < vertexCount) state.region[v] = 0;
  }
  for (auto h : constraints.handles) {
    std::sort(h.vertices.begin(), h.vertices.end());
    h.vertices.erase(std::unique(h.vertices.begin(), h.vertices.end()), h.vertices.end());
    if (!h.vertices.empty()) state.handles.push_back(std::move(h));
  }
  state.currentHandle = int(state.handles.size()) - 1;
  return state;
}

void UndoStack::push(EditCommand command) {
  commands_.resize(cursor_);
  if (saved_ && *saved_ > cursor_) saved_.reset();
  commands_.push_back(std::move(command));
  ++cursor_;
}

const EditCommand* UndoStack::undo() {
  if (!canUndo()) return nullptr;
  return &commands_[--cursor_];
}

const EditCommand* UndoStack::redo() {
  if (!canRedo()) return nullptr;
  return &commands_[cursor_++];
}

std::string UndoStack::undoName() const {
  return canUndo() ? commands_[cursor_ - 1].name : std::string();
}

void UndoStack::clear() {
  commands_.clear();
  cursor_ = 0;
  saved_ = 0;
}

}  // namespace engine::ui

#include "engine/ui/tools.hpp"

#include <GLFW/glfw3.h>

#include "engine/ui/camera_control.hpp"
#include "engine/ui/selection.hpp"

namespace engine::ui {

bool ToolController::shift(int mods) const {
  return shiftHeld_ || (mods & GLFW_MOD_SHIFT) != 0;
}

bool ToolController::control(int mods) const {
  return controlHeld_ || (mods & GLFW_MOD_CONTROL) != 0;
}

void ToolController::onKey(int key, int action, int mods) {
  const bool down = action != GLFW_RELEASE;
  switch (key) {
    case GLFW_KEY_LEFT_SHIFT:
    case GLFW_KEY_RIGHT_SHIFT:
      shiftHeld_ = down;
      return;
    case GLFW_KEY_LEFT_CONTROL:
    case GLFW_KEY_RIGHT_CONTROL:
      controlHeld_ = down;
      return;
    case GLFW_KEY_C:
      pickHeld_ = down;
      return;
    case GLFW_KEY_W:
    case GLFW_KEY_S:
      if (control(mods) && key == GLFW_KEY_S) break;
      fly_.y = down ? (key == GLFW_KEY_W ? 1.0 : -1.0) : 0.0;
      return;
    case GLFW_KEY_A:
    case GLFW_KEY_D:
      fly_.x = down ? (key == GLFW_KEY_D ? 1.0 : -1.0) : 0.0;
      return;
    default:
      break;
  }
  if (action != GLFW_PRESS) return;
  switch (key) {
    case GLFW_KEY_R:
      if (mode_ == ToolMode::MoveHandle || mode_ == ToolMode::HandleBox) return;
      mode_ = ToolMode::Lasso;
      lasso_.clear();
      lassoMods_ = mods | (shiftHeld_ ? GLFW_MOD_SHIFT : 0) | (controlHeld_ ? GLFW_MOD_CONTROL : 0);
      return;
    case GLFW_KEY_ENTER:
    case GLFW_KEY_SPACE:
      if (mode_ == ToolMode::Lasso) closeLasso(mods);
      return;
    case GLFW_KEY_ESCAPE:
      if (mode_ == ToolMode::Lasso || mode_ == ToolMode::HandleBox) {
        mode_ = ToolMode::Idle;
        lasso_.clear();
      }
      return;
    case GLFW_KEY_N:
      if (mode_ != ToolMode::Idle) return;
      {
        const EditState before = host_.state();
        newHandleGroup(host_.state());
        if (!(host_.state() == before)) host_.commit("new handle group", before, host_.pose());
      }
      return;
    case GLFW_KEY_F:
      if (!control(mods)) host_.homeView();
      return;
    case GLFW_KEY_Z:
      if (mode_ != ToolMode::Idle || !control(mods)) return;
      if (shift(mods))
        host_.redo();
      else
        host_.undo();
      return;
    default:
      return;
  }
}

void ToolController::closeLasso(int mods) {
  const std::vector<glm::dvec2> corners = std::move(lasso_);
  lasso_.clear();
  mode_ = ToolMode::Idle;
  if (corners.size() < 3) return;
  const int all = mods | lassoMods_;
  const RegionMode regionMode = shift(all)     ? RegionMode::Add
                                : control(all) ? RegionMode::Subtract
                                               : RegionMode::Replace;
  const ScreenPoints points = projectVertices(host_.camera(), host_.pose());
  const std::vector<std::uint8_t> mask = verticesInPolygon(points, corners);
  const EditState before = host_.state();
  applyRegion(host_.state(), mask, regionMode);
  if (!(host_.state() == before)) host_.commit("lasso", before, host_.pose());
}

void ToolController::finishHandleBox() {
  mode_ = ToolMode::Idle;
  const auto& camera = host_.camera();
  const ScreenPoints points = projectVertices(camera, host_.pose());
  const std::vector<std::uint8_t> visible = visibleVertices(camera, host_.rest().triangles, points);
  std::vector<std::uint32_t> picked;
  if (glm::length(cursor_ - press_) <= kClickSlop) {
    if (auto v = nearestVertex(points, visible, cursor_, kPickRadius)) picked.push_back(*v);
  } else {
    picked = verticesInRect(points, visible, press_, cursor_);
  }
  if (picked.empty()) return;
  const EditState before = host_.state();
  addToCurrentHandle(host_.state(), picked, host_.rest().positions);
  if (!(host_.state() == before)) host_.commit("add to handle", before, host_.pose());
}

bool ToolController::beginMove() {
  const EditState& state = host_.state();
  if (state.handles.empty()) return false;
  const auto& camera = host_.camera();
  const ScreenPoints points = projectVertices(camera, host_.pose());
  std::vector<std::uint8_t> mask = visibleVertices(camera, host_.rest().triangles, points);
  std::vector<std::uint8_t> inHandle(mask.size(), 0);
  for (const auto& h : state.handles)
    for (auto v : h.vertices) inHandle[v] = 1;
  for (std::size_t v = 0; v < mask.size(); ++v) mask[v] = mask[v] && inHandle[v];
  const auto vertex = nearestVertex(points, mask, cursor_, kPickRadius);
  if (!vertex) return false;
  moveGroup_ = handleOf(state, *vertex);
  if (moveGroup_ < 0) return false;
  const auto& p = host_.pose().row(*vertex);
  moveAnchor_ = onViewPlane(camera, cursor_, glm::dvec3(p(0), p(1), p(2)));
  moveStart_ = state.handles[std::size_t(moveGroup_)].transform.translate;
  before_ = state;
  poseBefore_ = host_.pose();
  mode_ = ToolMode::MoveHandle;
  return true;
}

void ToolController::onMouseButton(int button, int action, int mods) {
  if (button == GLFW_MOUSE_BUTTON_RIGHT || button == GLFW_MOUSE_BUTTON_MIDDLE) {
    if (action == GLFW_PRESS && cameraDrag_ == CameraDrag::None)
      cameraDrag_ = button == GLFW_MOUSE_BUTTON_RIGHT ? CameraDrag::Orbit : CameraDrag::Pan;
    else if (action == GLFW_RELEASE)
      cameraDrag_ = CameraDrag::None;
    return;
  }
  if (button != GLFW_MOUSE_BUTTON_LEFT) return;
  if (action == GLFW_PRESS) {
    press_ = cursor_;
    if (mode_ == ToolMode::Lasso) {
      lasso_.push_back(cursor_);
    } else if (mode_ == ToolMode::Idle && pickHeld_) {
      mode_ = ToolMode::HandleBox;
    } else if (mode_ == ToolMode::Idle) {
      beginMove();
    }
    (void)mods;
    return;
  }
  if (action != GLFW_RELEASE) return;
  if (mode_ == ToolMode::HandleBox) {
    finishHandleBox();
  } else if (mode_ == ToolMode::MoveHandle) {
    mode_ = ToolMode::Idle;
    if (!(host_.state() == before_)) host_.commit("move handle", before_, poseBefore_);
  }
}

void ToolController::onCursor(double x, double y) {
  const glm::dvec2 next(x, y);
  const glm::dvec2 delta = next - cursor_;
  cursor_ = next;
  if (cameraDrag_ == CameraDrag::Orbit) orbit(host_.camera(), delta);
  if (cameraDrag_ == CameraDrag::Pan) pan(host_.camera(), delta);
  if (mode_ == ToolMode::MoveHandle) {
    EditState& state = host_.state();
    if (moveGroup_ < 0 || moveGroup_ >= int(state.handles.size())) return;
    const glm::dvec3 hit = onViewPlane(host_.camera(), cursor_, moveAnchor_);
    const glm::dvec3 d = hit - moveAnchor_;
    state.handles[std::size_t(moveGroup_)].transform.translate =
        moveStart_ + Eigen::Vector3d(d.x, d.y, d.z);
    host_.stateChanged();
  }
}

void ToolController::onScroll(double /*dx*/, double dy) {
  if (dy != 0) zoom(host_.camera(), dy);
}

void ToolController::update(double seconds) {
  if (fly_ == glm::dvec2(0.0)) return;
  render::Camera& camera = host_.camera();
  const glm::dvec3 offset = camera.target - camera.eye;
  const glm::dvec3 forward = glm::normalize(offset);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
  // Half the distance to the target per second: fine near the mesh, quick from far away.
  const double speed = 0.5 * glm::length(offset);
  const glm::dvec3 step = seconds * speed * (fly_.y * forward + fly_.x * right);
  camera.eye += step;
  camera.target += step;
}

std::string ToolController::hint(const EditState& s) const {
  switch (mode_) {
    case ToolMode::Lasso:
      return lasso_.size() < 3 ? "Left-click the corners of the region (at least 3)."
                               : "ENTER or SPACE closes the lasso; ESC drops it.";
    case ToolMode::HandleBox:
      return "Release to add the visible vertices in the rectangle to the handle.";
    case ToolMode::MoveHandle:
      return "Drag to move the handle; release to finish (Ctrl+Z undoes).";
    case ToolMode::Idle:
      break;
  }
  if (s.region.empty())
    return "Press R and click around the part that may deform (the rest stays fixed).";
  if (s.handles.empty()) return "Hold C and click or drag over vertices to make a handle.";
  return "Left-drag an orange handle vertex to deform; N starts another handle.";
}

}  // namespace engine::ui

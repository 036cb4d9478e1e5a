#include "engine/ui/tools.hpp"

#include <cmath>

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

Gizmo ToolController::gizmo() const {
  Gizmo g;
  const EditState& state = host_.state();
  if (state.currentHandle < 0 || state.currentHandle >= int(state.handles.size())) return g;
  const arap::RigidTransform& t = state.handles[std::size_t(state.currentHandle)].transform;
  const Eigen::Vector3d c = t.pivot + t.translate;
  const render::Camera& camera = host_.camera();
  g.center = {c.x(), c.y(), c.z()};
  const double distance =
      glm::dot(g.center - camera.eye, glm::normalize(camera.target - camera.eye));
  if (distance <= camera.nearZ) return g;
  g.length = kGizmoPixels * 2.0 * distance * std::tan(camera.fovY / 2) / double(camera.height);
  g.centerPx = glm::dvec2(camera.project(g.center));
  for (int a = 0; a < 3; ++a) {
    glm::dvec3 tip = g.center;
    tip[a] += g.length;
    g.tipPx[a] = glm::dvec2(camera.project(tip));
  }
  g.visible = true;
  return g;
}

bool ToolController::beginGizmo(int mods) {
  const Gizmo g = gizmo();
  if (!g.visible) return false;
  int best = -1;
  double bestDistance = 7.0;  // pixels from the arrow
  for (int a = 0; a < 3; ++a) {
    const glm::dvec2 axis = g.tipPx[a] - g.centerPx;
    const double len2 = glm::dot(axis, axis);
    if (len2 < 100.0) continue;  // seen end-on: not draggable
    const double s = glm::clamp(glm::dot(cursor_ - g.centerPx, axis) / len2, 0.0, 1.0);
    if (s < 0.2) continue;  // leave the centre to the handle's own vertices
    const double d = glm::length(cursor_ - (g.centerPx + s * axis));
    if (d < bestDistance) best = a, bestDistance = d;
  }
  if (best < 0) return false;
  gizmoAxis_ = best;
  gizmoAtPress_ = g;
  before_ = host_.state();
  poseBefore_ = host_.pose();
  const auto& t = before_.handles[std::size_t(before_.currentHandle)].transform;
  moveStart_ = t.translate;
  turnStart_ = t.axis.isApprox(Eigen::Vector3d::Unit(best)) ? t.degrees : 0.0;
  mode_ = shift(mods) ? ToolMode::GizmoTurn : ToolMode::GizmoMove;
  return true;
}

void ToolController::dragGizmo() {
  EditState& state = host_.state();
  if (state.currentHandle < 0 || state.currentHandle >= int(state.handles.size())) return;
  arap::RigidTransform& t = state.handles[std::size_t(state.currentHandle)].transform;
  const glm::dvec2 delta = cursor_ - press_;
  if (mode_ == ToolMode::GizmoMove) {
    const glm::dvec2 axis = gizmoAtPress_.tipPx[gizmoAxis_] - gizmoAtPress_.centerPx;
    const double s = glm::dot(delta, axis) / glm::dot(axis, axis);
    t.translate = moveStart_ + s * gizmoAtPress_.length * Eigen::Vector3d::Unit(gizmoAxis_);
  } else {
    t.axis = Eigen::Vector3d::Unit(gizmoAxis_);
    t.degrees = turnStart_ + 0.5 * (delta.x - delta.y);  // half a degree per pixel
  }
  host_.stateChanged();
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
      if (!beginGizmo(mods)) beginMove();
    }
    return;
  }
  if (action != GLFW_RELEASE) return;
  if (mode_ == ToolMode::HandleBox) {
    finishHandleBox();
  } else if (mode_ == ToolMode::MoveHandle || mode_ == ToolMode::GizmoMove ||
             mode_ == ToolMode::GizmoTurn) {
    const char* name = mode_ == ToolMode::GizmoTurn ? "turn handle" : "move handle";
    mode_ = ToolMode::Idle;
    gizmoAxis_ = -1;
    if (!(host_.state() == before_)) host_.commit(name, before_, poseBefore_);
  }
}

void ToolController::onCursor(double x, double y) {
  const glm::dvec2 next(x, y);
  const glm::dvec2 delta = next - cursor_;
  cursor_ = next;
  if (cameraDrag_ == CameraDrag::Orbit) orbit(host_.camera(), delta);
  if (cameraDrag_ == CameraDrag::Pan) pan(host_.camera(), delta);
  if (mode_ == ToolMode::GizmoMove || mode_ == ToolMode::GizmoTurn) dragGizmo();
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
    case ToolMode::GizmoMove:
      return "Drag to move the handle; release to finish (Ctrl+Z undoes).";
    case ToolMode::GizmoTurn:
      return "Drag to turn the handle about the axis; release to finish.";
    case ToolMode::Idle:
      break;
  }
  if (s.region.empty())
    return "Press R and click around the part that may deform (the rest stays fixed).";
  if (s.handles.empty()) return "Hold C and click or drag over vertices to make a handle.";
  return "Left-drag an orange handle vertex or a gizmo arrow (Shift: turn) to deform; N starts "
         "another handle.";
}

}  // namespace engine::ui

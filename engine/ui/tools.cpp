#include "engine/ui/tools.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include <Eigen/Geometry>

#include "engine/ui/keys.hpp"

#include "engine/ui/camera_control.hpp"
#include "engine/ui/selection.hpp"

namespace engine::ui {

bool ToolController::shift(int mods) const {
  return shiftHeld_ || (mods & kModShift) != 0;
}

bool ToolController::control(int mods) const {
  return controlHeld_ || (mods & kModControl) != 0;
}

void ToolController::onKey(int key, int action, int mods) {
  const bool down = action != kRelease;
  switch (key) {
    case kKeyLeftShift:
    case kKeyRightShift:
      shiftHeld_ = down;
      return;
    case kKeyLeftControl:
    case kKeyRightControl:
      controlHeld_ = down;
      return;
    case kKeyC:
      pickHeld_ = down;
      return;
    case kKeyW:
    case kKeyS:
      if (control(mods) && key == kKeyS) break;
      fly_.y = down ? (key == kKeyW ? 1.0 : -1.0) : 0.0;
      return;
    case kKeyA:
    case kKeyD:
      fly_.x = down ? (key == kKeyD ? 1.0 : -1.0) : 0.0;
      return;
    default:
      break;
  }
  if (action == kRelease) return;
  switch (key) {  // held down, these repeat
    case kKeyLeftBracket:
      setBrushRadius(brushRadius_ / kBrushStep);
      return;
    case kKeyRightBracket:
      setBrushRadius(brushRadius_ * kBrushStep);
      return;
    default:
      break;
  }
  if (action != kPress) return;
  const bool idle = mode_ == ToolMode::Idle || mode_ == ToolMode::Brush;
  switch (key) {
    case kKeyR:
      if (mode_ == ToolMode::MoveHandle || mode_ == ToolMode::HandleBox ||
          mode_ == ToolMode::BrushStroke)
        return;
      // A gizmo drag in progress ends here, as its release would have ended it: committed, so
      // that it can be undone.
      if (mode_ == ToolMode::GizmoMove || mode_ == ToolMode::GizmoTurn ||
          mode_ == ToolMode::GizmoRing)
        finishDrag();
      mode_ = ToolMode::Lasso;
      lasso_.clear();
      lassoMods_ = mods | (shiftHeld_ ? kModShift : 0) | (controlHeld_ ? kModControl : 0);
      return;
    case kKeyEnter:
    case kKeySpace:
      if (mode_ == ToolMode::Lasso) closeLasso(mods);
      return;
    case kKeyB:
      if (mode_ == ToolMode::Brush) {
        mode_ = ToolMode::Idle;
      } else if (mode_ == ToolMode::Idle || mode_ == ToolMode::Lasso) {
        mode_ = ToolMode::Brush;
        lasso_.clear();
      }
      return;
    case kKeyEscape:
      if (mode_ == ToolMode::Lasso || mode_ == ToolMode::HandleBox || mode_ == ToolMode::Brush) {
        mode_ = ToolMode::Idle;
        lasso_.clear();
      } else if (mode_ == ToolMode::BrushStroke) {
        // The stroke is dropped; the brush stays in hand.
        host_.state() = before_;
        host_.selectionChanged();
        mode_ = ToolMode::Brush;
      }
      return;
    case kKeyN:
      if (!idle) return;
      {
        const EditState before = host_.state();
        newHandleGroup(host_.state());
        if (!(host_.state() == before)) host_.commit("new handle group", before, host_.pose());
      }
      return;
    case kKeyF:
      if (!control(mods)) host_.homeView();
      return;
    case kKeyZ:
      if (!idle || !control(mods)) return;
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
  const std::vector<std::uint8_t> visible = visibleVertices(camera, host_.surface(), points);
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
  std::vector<std::uint8_t> mask = visibleVertices(camera, host_.surface(), points);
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
  const arap::HandleGroup& group = state.handles[std::size_t(state.currentHandle)];
  if (group.vertices.empty()) return g;  // nothing to move: no gizmo (and none at the origin)
  const arap::RigidTransform& t = group.transform;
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
    glm::dvec3 u(0.0), w(0.0);  // the other two axes, in order: the ring turns u towards w
    u[(a + 1) % 3] = 1.0;
    w[(a + 2) % 3] = 1.0;
    const double r = Gizmo::kRingScale * g.length;
    g.ringPx[a].resize(Gizmo::kRingSegments);
    for (int k = 0; k < Gizmo::kRingSegments; ++k) {
      const double angle = 2.0 * std::numbers::pi * k / Gizmo::kRingSegments;
      const glm::dvec3 p = g.center + r * (std::cos(angle) * u + std::sin(angle) * w);
      g.ringPx[a][std::size_t(k)] = glm::dvec2(camera.project(p));
    }
  }
  g.visible = true;
  return g;
}

bool ToolController::beginGizmo(int mods) {
  const Gizmo g = gizmo();
  if (!g.visible) return false;
  const bool planar = host_.planar();
  int best = -1;
  double bestDistance = 7.0;  // pixels from the arrow
  for (int a = 0; a < 3; ++a) {
    const glm::dvec2 axis = g.tipPx[a] - g.centerPx;
    const double len2 = glm::dot(axis, axis);
    if (len2 < 100.0) continue;      // seen end-on: not draggable
    if (planar && a == 2) continue;  // out of the plane
    const double s = glm::clamp(glm::dot(cursor_ - g.centerPx, axis) / len2, 0.0, 1.0);
    if (s < 0.2) continue;  // leave the centre to the handle's own vertices
    const double d = glm::length(cursor_ - (g.centerPx + s * axis));
    if (d < bestDistance) best = a, bestDistance = d;
  }
  bool ring = false;
  if (best < 0) {
    double ringDistance = 6.0;  // pixels from the ring's outline
    for (int a = 0; a < 3; ++a) {
      const auto& r = g.ringPx[a];
      // A ring seen nearly edge-on is a line through the centre, where no angle can be read:
      // not draggable (as an arrow seen end-on). Its projected area tells.
      double area = 0;
      for (std::size_t k = 0; k < r.size(); ++k) {
        const glm::dvec2 p = r[k] - g.centerPx, q = r[(k + 1) % r.size()] - g.centerPx;
        area += 0.5 * (p.x * q.y - p.y * q.x);
      }
      if (planar && a != 2) continue;  // would turn out of the plane
      const double radius = Gizmo::kRingScale * kGizmoPixels;
      if (std::abs(area) < 0.2 * std::numbers::pi * radius * radius) continue;
      for (std::size_t k = 0; k < r.size(); ++k) {
        const glm::dvec2 p = r[k], q = r[(k + 1) % r.size()];
        const glm::dvec2 pq = q - p;
        const double len2 = glm::dot(pq, pq);
        const double s = len2 > 0 ? glm::clamp(glm::dot(cursor_ - p, pq) / len2, 0.0, 1.0) : 0.0;
        const double d = glm::length(cursor_ - (p + s * pq));
        if (d < ringDistance) best = a, ringDistance = d, ring = true;
      }
    }
  }
  if (best < 0) return false;
  // Shift on an arrow of a planar model turns about z, the one axis that keeps the plane.
  if (planar && !ring && shift(mods)) best = 2;
  gizmoAxis_ = best;
  gizmoAtPress_ = g;
  before_ = host_.state();
  poseBefore_ = host_.pose();
  const auto& t = before_.handles[std::size_t(before_.currentHandle)].transform;
  moveStart_ = t.translate;
  turnStart_ = t.axis.isApprox(Eigen::Vector3d::Unit(best)) ? t.degrees : 0.0;
  mode_ = ring ? ToolMode::GizmoRing : shift(mods) ? ToolMode::GizmoTurn : ToolMode::GizmoMove;
  if (ring) {
    ringAngle_ = 0;
    ringLast_ = cursor_;
    // Screen angles grow clockwise (y points down): seen from the side the axis points to,
    // a positive turn about it is counter-clockwise.
    const render::Camera& camera = host_.camera();
    ringSign_ = glm::dot(camera.eye - g.center, glm::dvec3(best == 0, best == 1, best == 2)) > 0
                    ? -1.0
                    : 1.0;
  }
  return true;
}

void ToolController::dragRing() {
  EditState& state = host_.state();
  if (state.currentHandle < 0 || state.currentHandle >= int(state.handles.size())) return;
  arap::RigidTransform& t = state.handles[std::size_t(state.currentHandle)].transform;
  const arap::RigidTransform& start = before_.handles[std::size_t(state.currentHandle)].transform;
  const glm::dvec2 c = gizmoAtPress_.centerPx;
  const glm::dvec2 a = ringLast_ - c, b = cursor_ - c;
  if (glm::length(a) < 1.0 || glm::length(b) < 1.0) return;
  // Summed step by step, so that more than half a turn keeps counting.
  ringAngle_ += std::atan2(a.x * b.y - a.y * b.x, glm::dot(a, b));
  ringLast_ = cursor_;
  const double degrees = ringSign_ * ringAngle_ * 180.0 / std::numbers::pi;
  const Eigen::Vector3d axis = Eigen::Vector3d::Unit(gizmoAxis_);
  if (start.degrees == 0.0 || start.axis.normalized().isApprox(axis)) {
    // Stays an exact turn about a world axis: no round trip through a matrix.
    t.axis = axis;
    t.degrees = (start.degrees == 0.0 ? 0.0 : start.degrees) + degrees;
  } else {
    // The turn about the ring's axis, after the group's rotation, as one axis and angle
    // about the same pivot (the moved centre stays where it is).
    const Eigen::AngleAxisd turned(Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, axis) *
                                   Eigen::Quaterniond(start.rotation()));
    t.axis = turned.axis();
    t.degrees = turned.angle() * 180.0 / std::numbers::pi;
  }
  host_.stateChanged();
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
  if (button == kMouseRight || button == kMouseMiddle) {
    if (action == kPress && cameraDrag_ == CameraDrag::None) {
      cameraDrag_ = button == kMouseRight ? CameraDrag::Orbit : CameraDrag::Pan;
      if (cameraDrag_ == CameraDrag::Orbit) {
        const auto hit = surfaceAt(cursor_);
        orbitPivot_ = hit ? hit->point : render::boundsOf(host_.pose()).center();
      }
    } else if (action == kRelease)
      cameraDrag_ = CameraDrag::None;
    return;
  }
  if (button != kMouseLeft) return;
  if (action == kPress) {
    press_ = cursor_;
    if (mode_ == ToolMode::Brush) {
      beginStroke(mods);
    } else if (mode_ == ToolMode::Lasso) {
      lasso_.push_back(cursor_);
    } else if (mode_ == ToolMode::Idle && pickHeld_) {
      mode_ = ToolMode::HandleBox;
    } else if (mode_ == ToolMode::Idle) {
      if (!beginGizmo(mods)) beginMove();
    }
    return;
  }
  if (action != kRelease) return;
  if (mode_ == ToolMode::BrushStroke) {
    mode_ = ToolMode::Brush;
    const char* name = stroke_.handle
                           ? (stroke_.erase ? "brush: out of the handles" : "brush: handle")
                       : stroke_.erase ? "brush: out of the region"
                                       : "brush: region";
    if (!(host_.state() == before_)) host_.commit(name, before_, poseBefore_);
  } else if (mode_ == ToolMode::HandleBox) {
    finishHandleBox();
  } else if (mode_ == ToolMode::MoveHandle || mode_ == ToolMode::GizmoMove ||
             mode_ == ToolMode::GizmoTurn || mode_ == ToolMode::GizmoRing) {
    finishDrag();
  }
}

void ToolController::finishDrag() {
  const char* name =
      mode_ == ToolMode::GizmoTurn || mode_ == ToolMode::GizmoRing ? "turn handle" : "move handle";
  mode_ = ToolMode::Idle;
  gizmoAxis_ = -1;
  if (!(host_.state() == before_)) host_.commit(name, before_, poseBefore_);
}

void ToolController::onCursor(double x, double y) {
  const glm::dvec2 next(x, y);
  const glm::dvec2 delta = next - cursor_;
  cursor_ = next;
  if (cameraDrag_ == CameraDrag::Orbit && !host_.planar())
    orbit(host_.camera(), delta, orbitPivot_);
  if (cameraDrag_ == CameraDrag::Pan) pan(host_.camera(), delta);
  if (mode_ == ToolMode::GizmoMove || mode_ == ToolMode::GizmoTurn) dragGizmo();
  if (mode_ == ToolMode::GizmoRing) dragRing();
  if (mode_ == ToolMode::BrushStroke) {
    paint(strokeLast_, cursor_);
    strokeLast_ = cursor_;
  }
  if (mode_ == ToolMode::MoveHandle) {
    EditState& state = host_.state();
    if (moveGroup_ < 0 || moveGroup_ >= int(state.handles.size())) return;
    const glm::dvec3 hit = onViewPlane(host_.camera(), cursor_, moveAnchor_);
    glm::dvec3 d = hit - moveAnchor_;
    if (host_.planar()) d.z = 0;  // the top view's plane is z = const already; round-off aside
    state.handles[std::size_t(moveGroup_)].transform.translate =
        moveStart_ + Eigen::Vector3d(d.x, d.y, d.z);
    host_.stateChanged();
  }
}

void ToolController::onScroll(double /*dx*/, double dy) {
  if (dy == 0) return;
  // Towards the surface under the cursor; off the mesh, towards the point of the target's
  // view plane there, so that whatever is under the cursor stays under it.
  const auto hit = surfaceAt(cursor_);
  const render::Camera& camera = host_.camera();
  zoom(host_.camera(), dy, hit ? hit->point : onViewPlane(camera, cursor_, camera.target));
}

std::optional<SurfaceHit> ToolController::surfaceAt(const glm::dvec2& pixel) const {
  const render::Camera& camera = host_.camera();
  if (pixel.x < 0 || pixel.y < 0 || pixel.x > camera.width || pixel.y > camera.height)
    return std::nullopt;
  return castRay(camera.unproject(pixel), host_.pose(), host_.surface());
}

void ToolController::setBrushRadius(double pixels) {
  brushRadius_ = std::clamp(pixels, kMinBrushRadius, kMaxBrushRadius);
}

ToolController::BrushAction ToolController::brushAction() const {
  if (mode_ == ToolMode::BrushStroke) return stroke_;
  return {pickHeld_, controlHeld_};
}

void ToolController::beginStroke(int mods) {
  stroke_ = {pickHeld_, control(mods)};
  before_ = host_.state();
  poseBefore_ = host_.pose();
  strokePoints_ = {};  // made by the first dab
  strokeLast_ = cursor_;
  mode_ = ToolMode::BrushStroke;
  paint(cursor_, cursor_);
}

void ToolController::paint(const glm::dvec2& from, const glm::dvec2& to) {
  const render::Camera& camera = host_.camera();
  const render::Camera& seen = strokeCamera_;
  if (strokePoints_.pixels.empty() || camera.eye != seen.eye || camera.target != seen.target ||
      camera.up != seen.up || camera.fovY != seen.fovY || camera.width != seen.width ||
      camera.height != seen.height) {
    // Once per stroke (and per camera move during one): a depth raster of the whole mesh is
    // too dear for every mouse event.
    strokeCamera_ = camera;
    strokePoints_ = projectVertices(camera, host_.pose());
    strokeVisible_ = visibleVertices(camera, host_.surface(), strokePoints_);
    // On a volume the region is a part of the solid, not of its skin: the region brush paints
    // through it, as the lasso takes every vertex inside its outline, so that the interior
    // and the far side under the stroke are free to follow (else they would stay fixed).
    if (!stroke_.handle && host_.rest().tetrahedra.rows() > 0) strokeVisible_.clear();
  }
  const std::vector<std::uint32_t> ids =
      verticesNearSegment(strokePoints_, strokeVisible_, from, to, brushRadius_);
  if (ids.empty()) return;
  EditState& state = host_.state();
  bool changed = false;
  if (stroke_.handle) {
    if (stroke_.erase)
      removeFromHandles(state, ids, host_.rest().positions);
    else
      addToCurrentHandle(state, ids, host_.rest().positions);
    changed = true;  // the release compares the whole state
  } else if (!stroke_.erase) {
    // The first stroke on a mesh without a region makes one: the rest becomes fixed.
    if (state.region.size() != strokePoints_.pixels.size())
      state.region.assign(strokePoints_.pixels.size(), 0);
    for (auto v : ids) changed |= std::exchange(state.region[v], std::uint8_t(1)) != 1;
  } else if (!state.region.empty()) {  // no region: nothing is fixed, nothing to take out
    for (auto v : ids) changed |= std::exchange(state.region[v], std::uint8_t(0)) != 0;
  }
  if (changed) host_.selectionChanged();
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
    case ToolMode::GizmoRing:
      return "Drag to turn the handle about the axis; release to finish.";
    case ToolMode::Brush:
      return "Left-drag paints the region (Ctrl: erases; hold C: paints the handle). "
             "[ and ] size the brush; B or ESC puts it away.";
    case ToolMode::BrushStroke:
      return "Release to finish the stroke (one undo step); ESC drops it.";
    case ToolMode::Idle:
      break;
  }
  if (s.region.empty())
    return "Press R and click around the part that may deform, or B and paint it (the rest "
           "stays fixed).";
  if (s.handles.empty()) return "Hold C and click or drag over vertices to make a handle.";
  return "Left-drag an orange handle vertex, a gizmo arrow (moves) or a ring (turns) to deform; "
         "N starts another handle.";
}

}  // namespace engine::ui

#pragma once
// The editing tools as one state machine fed by input events (GLFW codes), so that a replayed
// script and a person's hands take the same path. The tools read the camera and the pose
// through a host and write plain data: the region mask and handle groups of the EditState.
//   R, clicks, ENTER/SPACE  polygon lasso (Shift adds to the region, Ctrl subtracts; ESC drops)
//   B, left drag            brush: paint visible vertices into the region (a volume's: all
//                           under the brush, the interior too; Ctrl: out of it;
//                           C held: into the current handle group, Ctrl+C: out of the handles);
//                           [ and ] size it; B or ESC puts it away
//   C + click / C + drag    add the vertex under the cursor / visible vertices in a rectangle
//   N                       start a new handle group
//   left drag on a handle   move its group in the view plane
//   drag a gizmo arrow      move the current group along that axis (Shift: turn about it)
//   drag a gizmo ring       turn the current group about the ring's axis
//   right / middle drag     orbit about the point under the cursor (else the mesh's centre) /
//                           pan; wheel: zoom towards the point under the cursor; F: home view
//                           (a planar model: no orbit, and handles stay in the plane)
//   W A S D (held)          fly: forward, left, back, right
//   Ctrl+Z, Ctrl+Shift+Z    undo, redo
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "arap/mesh.hpp"
#include "engine/render/camera.hpp"
#include "engine/ui/edit_state.hpp"
#include "engine/ui/selection.hpp"

namespace engine::ui {

class ToolHost {
 public:
  virtual ~ToolHost() = default;
  virtual render::Camera& camera() = 0;
  virtual void homeView() = 0;
  virtual const arap::Mesh& rest() const = 0;
  /// Current deformed positions (#V by 3), what the user sees.
  virtual const arap::Positions& pose() const = 0;
  /// The triangles drawn over the pose (#F by 3): the rest mesh's (a volume's boundary), or a
  /// sliced volume's cut solid. Picking and the depth test of vertices act on these.
  virtual const arap::Triangles& surface() const { return rest().triangles; }
  virtual EditState& state() = 0;
  /// state() changed during a gesture; the constraints follow, no undo entry yet.
  virtual void stateChanged() = 0;
  /// state() changed during a brush stroke: what is drawn follows; the solver takes the stroke
  /// when it is committed.
  virtual void selectionChanged() {}
  /// A finished edit: state() holds the result; `before` and `poseBefore` what it replaced.
  virtual void commit(const std::string& name, const EditState& before,
                      const arap::Positions& poseBefore) = 0;
  virtual void undo() = 0;
  virtual void redo() = 0;
  /// A planar model (dimension 2): the view does not orbit out of its top view, and handles
  /// move and turn only in the plane (no z moves, turns about z only).
  virtual bool planar() const { return false; }
};

/// Brush: the brush is the left button's tool, between strokes; BrushStroke: painting.
enum class ToolMode {
  Idle,
  Lasso,
  HandleBox,
  MoveHandle,
  GizmoMove,
  GizmoTurn,
  GizmoRing,
  Brush,
  BrushStroke
};

/// The axes gizmo of the current handle group, in pixels: arrows along world x, y and z from
/// the group's moved pivot, and a ring about each axis. Not shown for an empty group.
struct Gizmo {
  static constexpr int kRingSegments = 48;
  static constexpr double kRingScale = 0.8;  // ring radius / arrow length
  bool visible = false;
  glm::dvec3 center{0.0};  // world
  double length = 0;       // world length of each arrow
  glm::dvec2 centerPx{0.0};
  glm::dvec2 tipPx[3] = {glm::dvec2(0.0), glm::dvec2(0.0), glm::dvec2(0.0)};
  /// Ring a: the circle of radius kRingScale·length about axis a, kRingSegments corners in
  /// pixels (closed).
  std::vector<glm::dvec2> ringPx[3];
};

class ToolController {
 public:
  explicit ToolController(ToolHost& host) : host_(host) {}

  void onKey(int key, int action, int mods);
  void onMouseButton(int button, int action, int mods);
  void onCursor(double x, double y);
  void onScroll(double dx, double dy);
  /// Advances held-key motion (fly mode) by `seconds`.
  void update(double seconds);

  ToolMode mode() const { return mode_; }
  /// A handle or the camera is being dragged.
  bool dragging() const {
    return mode_ == ToolMode::MoveHandle || mode_ == ToolMode::GizmoMove ||
           mode_ == ToolMode::GizmoTurn || mode_ == ToolMode::GizmoRing ||
           cameraDrag_ != CameraDrag::None;
  }
  Gizmo gizmo() const;
  /// The arrow or ring being dragged (0 x, 1 y, 2 z), or −1.
  int gizmoAxis() const { return gizmoAxis_; }
  /// A ring, not an arrow, is being dragged.
  bool ringDrag() const { return mode_ == ToolMode::GizmoRing; }
  /// The surface under a pixel of the current pose, or nullopt.
  std::optional<SurfaceHit> surfaceAt(const glm::dvec2& pixel) const;
  /// Where the last right press put the orbit's pivot.
  glm::dvec3 orbitPivot() const { return orbitPivot_; }

  static constexpr double kGizmoPixels = 80.0;  // on-screen arrow length
  const std::vector<glm::dvec2>& lassoCorners() const { return lasso_; }
  glm::dvec2 cursor() const { return cursor_; }
  glm::dvec2 pressPosition() const { return press_; }
  bool pickKeyHeld() const { return pickHeld_; }
  bool brushOn() const { return mode_ == ToolMode::Brush || mode_ == ToolMode::BrushStroke; }
  /// Brush radius in pixels, kept within [kMinBrushRadius, kMaxBrushRadius].
  double brushRadius() const { return brushRadius_; }
  void setBrushRadius(double pixels);
  /// What the stroke in progress does, or one started now would: paint the handle (else the
  /// region), erase (else add).
  struct BrushAction {
    bool handle = false;
    bool erase = false;
  };
  BrushAction brushAction() const;
  static constexpr double kMinBrushRadius = 2.0;
  static constexpr double kMaxBrushRadius = 400.0;
  static constexpr double kBrushStep = 1.25;  // [ divides the radius by this, ] multiplies
  /// One line telling the next step, for the tutorial panel.
  std::string hint(const EditState& state) const;

  static constexpr double kPickRadius = 12.0;  // pixels
  static constexpr double kClickSlop = 4.0;    // pixels a click may move and stay a click

 private:
  enum class CameraDrag { None, Orbit, Pan };
  void closeLasso(int mods);
  void finishHandleBox();
  /// Ends a handle or gizmo drag: back to Idle, the drag committed when it changed anything.
  void finishDrag();
  bool beginMove();
  bool beginGizmo(int mods);
  void dragGizmo();
  void dragRing();
  void beginStroke(int mods);
  void paint(const glm::dvec2& from, const glm::dvec2& to);
  bool shift(int mods) const;
  bool control(int mods) const;

  ToolHost& host_;
  ToolMode mode_ = ToolMode::Idle;
  CameraDrag cameraDrag_ = CameraDrag::None;
  std::vector<glm::dvec2> lasso_;
  int lassoMods_ = 0;
  glm::dvec2 cursor_{0.0};
  glm::dvec2 press_{0.0};
  bool pickHeld_ = false;
  bool shiftHeld_ = false;
  bool controlHeld_ = false;
  glm::dvec2 fly_{0.0};  // held W/S (y) and D/A (x): −1, 0 or 1
  // MoveHandle: the group, where the press hit, and what to put back or record.
  int moveGroup_ = -1;
  glm::dvec3 moveAnchor_{0.0};
  Eigen::Vector3d moveStart_ = Eigen::Vector3d::Zero();
  int gizmoAxis_ = -1;
  Gizmo gizmoAtPress_;
  double turnStart_ = 0;
  double ringAngle_ = 0;      // radians turned so far in a ring drag (screen angle, unwrapped)
  glm::dvec2 ringLast_{0.0};  // cursor at the last step of a ring drag
  double ringSign_ = 1;       // +1 when the ring's axis points away from the eye
  glm::dvec3 orbitPivot_{0.0};
  double brushRadius_ = 20.0;
  BrushAction stroke_;          // of the stroke in progress
  glm::dvec2 strokeLast_{0.0};  // cursor at the last dab
  // The pose's vertices as the stroke's camera sees them, made again if the camera moves.
  render::Camera strokeCamera_;
  ScreenPoints strokePoints_;
  std::vector<std::uint8_t> strokeVisible_;
  EditState before_;
  arap::Positions poseBefore_;
};

}  // namespace engine::ui

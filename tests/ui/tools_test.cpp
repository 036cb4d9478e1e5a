// Selection and the tool state machine, driven by events on the built-in tube at the home view.
#include <gtest/gtest.h>
#include "engine/ui/keys.hpp"

#include <numbers>

#include <Eigen/Geometry>

#include "arap/generate.hpp"
#include "arap/scenario.hpp"
#include "engine/ui/edit_state.hpp"
#include "engine/ui/selection.hpp"
#include "engine/ui/tools.hpp"

namespace engine::ui {
namespace {

TEST(Selection, PointInPolygonSquareAndConcave) {
  const std::vector<glm::dvec2> square = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  EXPECT_TRUE(pointInPolygon({5, 5}, square));
  EXPECT_FALSE(pointInPolygon({15, 5}, square));
  EXPECT_FALSE(pointInPolygon({-1, -1}, square));
  // A "U": the notch between the arms is outside.
  const std::vector<glm::dvec2> u = {{0, 0},   {30, 0},  {30, 30}, {20, 30},
                                     {20, 10}, {10, 10}, {10, 30}, {0, 30}};
  EXPECT_TRUE(pointInPolygon({5, 20}, u));
  EXPECT_TRUE(pointInPolygon({25, 20}, u));
  EXPECT_FALSE(pointInPolygon({15, 20}, u));
  EXPECT_TRUE(pointInPolygon({15, 5}, u));
}

TEST(Selection, RectUsesVisibilityAndAnyCornerOrder) {
  ScreenPoints points;
  points.pixels = {{1, 1, 0.5}, {5, 5, 0.5}, {9, 2, 0.5}, {20, 20, 0.5}};
  points.inFront = {1, 1, 1, 1};
  const std::vector<std::uint8_t> visible = {1, 0, 1, 1};
  EXPECT_EQ(verticesInRect(points, visible, {10, 10}, {0, 0}), (std::vector<std::uint32_t>{0, 2}));
  EXPECT_EQ(verticesInRect(points, {}, {0, 0}, {10, 10}), (std::vector<std::uint32_t>{0, 1, 2}));
}

TEST(Selection, DepthTestHidesTheBackOfTheTube) {
  const arap::Mesh tube = arap::makeTube();
  const auto camera = render::homeView(render::boundsOf(tube.positions), 640, 400);
  const ScreenPoints points = projectVertices(camera, tube.positions);
  const auto visible = visibleVertices(camera, tube.triangles, points);
  int front = 0, frontSeen = 0, back = 0, backSeen = 0;
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v) {
    const double z = tube.positions(v, 2);
    if (std::abs(tube.positions(v, 0)) > 0.9) continue;  // away from the caps
    if (z > 0.2) ++front, frontSeen += visible[std::size_t(v)];
    if (z < -0.2) ++back, backSeen += visible[std::size_t(v)];
  }
  ASSERT_GT(front, 0);
  EXPECT_EQ(frontSeen, front);
  EXPECT_EQ(backSeen, 0) << "of " << back;
}

/// A host over a fixed pose (the rest pose), recording commits.
class FakeHost : public ToolHost {
 public:
  FakeHost() : mesh_(arap::makeTube(16, 8)) { homeView(); }
  render::Camera& camera() override { return camera_; }
  void homeView() override {
    camera_ = render::homeView(render::boundsOf(mesh_.positions), 640, 400);
  }
  const arap::Mesh& rest() const override { return mesh_; }
  const arap::Positions& pose() const override { return mesh_.positions; }
  EditState& state() override { return state_; }
  void stateChanged() override { ++changes; }
  void commit(const std::string& name, const EditState&, const arap::Positions&) override {
    commits.push_back(name);
  }
  void undo() override { commits.push_back("undo"); }
  void redo() override { commits.push_back("redo"); }

  glm::dvec2 pixelOf(const glm::dvec3& p) const { return glm::dvec2(camera_.project(p)); }

  std::vector<std::string> commits;
  int changes = 0;

 private:
  arap::Mesh mesh_;
  render::Camera camera_;
  EditState state_;
};

void click(ToolController& tools, const glm::dvec2& p) {
  tools.onCursor(p.x, p.y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  tools.onMouseButton(kMouseLeft, kRelease, 0);
}

TEST(Tools, LassoHandlesAndDrag) {
  FakeHost host;
  ToolController tools(host);
  // Lasso x > 1/16 (between two rings of vertices, so perspective cannot move one across).
  const glm::dvec2 a = host.pixelOf({0.0625, 0.6, 0}), b = host.pixelOf({1.4, -0.6, 0});
  tools.onKey(kKeyR, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Lasso);
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) click(tools, p);
  tools.onKey(kKeyEnter, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Idle);
  const auto& region = host.state().region;
  ASSERT_EQ(region.size(), host.rest().vertexCount());
  for (Eigen::Index v = 0; v < host.rest().positions.rows(); ++v)
    EXPECT_EQ(region[std::size_t(v)] != 0, host.rest().positions(v, 0) > 0.0625) << v;

  // Ctrl-lasso subtracts x > 9/16 again.
  const glm::dvec2 c = host.pixelOf({0.5625, 0.6, 0});
  tools.onKey(kKeyR, kPress, kModControl);
  for (glm::dvec2 p : {c, glm::dvec2(b.x, c.y), b, glm::dvec2(c.x, b.y)}) click(tools, p);
  tools.onKey(kKeySpace, kPress, 0);
  for (Eigen::Index v = 0; v < host.rest().positions.rows(); ++v) {
    const double x = host.rest().positions(v, 0);
    EXPECT_EQ(region[std::size_t(v)] != 0, x > 0.0625 && x < 0.5625) << v;
  }

  // C + drag over the right end picks its visible vertices only.
  tools.onKey(kKeyC, kPress, 0);
  const glm::dvec2 r0 = host.pixelOf({0.99, 0.4, 0}), r1 = host.pixelOf({1.3, -0.4, 0});
  tools.onCursor(r0.x, r0.y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  tools.onCursor(r1.x, r1.y);
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  tools.onKey(kKeyC, kRelease, 0);
  ASSERT_EQ(host.state().handles.size(), 1u);
  for (auto v : host.state().handles[0].vertices) {
    EXPECT_GE(host.rest().positions(v, 0), 0.95);
    EXPECT_GT(host.rest().positions(v, 2), -0.01) << "hidden vertex " << v << " picked";
  }

  // Dragging a handle vertex 50 px up moves the group up in the view plane (+y in world).
  const auto v0 = host.state().handles[0].vertices.back();
  const glm::dvec2 p0 = host.pixelOf(
      {host.rest().positions(v0, 0), host.rest().positions(v0, 1), host.rest().positions(v0, 2)});
  tools.onCursor(p0.x, p0.y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::MoveHandle);
  tools.onCursor(p0.x, p0.y - 50);
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  const auto t = host.state().handles[0].transform.translate;
  EXPECT_GT(t.y(), 0.05);
  EXPECT_NEAR(t.x(), 0.0, 1e-9);
  EXPECT_NEAR(t.z(), 0.0, 1e-9);
  EXPECT_EQ(host.commits,
            (std::vector<std::string>{"lasso", "lasso", "add to handle", "move handle"}));

  tools.onKey(kKeyZ, kPress, kModControl);
  tools.onKey(kKeyZ, kPress, kModControl | kModShift);
  EXPECT_EQ(host.commits.back(), "redo");
}

TEST(Tools, GizmoMovesAlongAndTurnsAboutAnAxis) {
  FakeHost host;
  ToolController tools(host);
  EXPECT_FALSE(tools.gizmo().visible);
  const std::vector<std::uint32_t> ids = {0, 1, 2};
  addToCurrentHandle(host.state(), ids, host.rest().positions);
  const Gizmo g = tools.gizmo();
  ASSERT_TRUE(g.visible);
  EXPECT_NEAR(glm::length(g.tipPx[0] - g.centerPx), ToolController::kGizmoPixels, 2.0);
  // Drag the x arrow 40 px to the right: half an arrow along +x.
  const glm::dvec2 onX = 0.5 * (g.centerPx + g.tipPx[0]);
  tools.onCursor(onX.x, onX.y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::GizmoMove);
  tools.onCursor(onX.x + 40, onX.y);
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  const auto& t = host.state().handles[0].transform;
  EXPECT_NEAR(t.translate.x(), 0.5 * g.length, 1e-9);
  EXPECT_EQ(t.translate.y(), 0.0);
  EXPECT_EQ(t.translate.z(), 0.0);
  // Shift-drag on the y arrow turns about y.
  const Gizmo g2 = tools.gizmo();
  const glm::dvec2 onY = 0.5 * (g2.centerPx + g2.tipPx[1]);
  tools.onCursor(onY.x, onY.y);
  tools.onMouseButton(kMouseLeft, kPress, kModShift);
  EXPECT_EQ(tools.mode(), ToolMode::GizmoTurn);
  tools.onCursor(onY.x + 60, onY.y);
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  EXPECT_EQ(t.axis, Eigen::Vector3d::UnitY());
  EXPECT_DOUBLE_EQ(t.degrees, 30.0);
  EXPECT_EQ(host.commits, (std::vector<std::string>{"move handle", "turn handle"}));
}

// R during a gizmo drag starts the lasso; the drag so far is committed first (undoable), and
// the release that follows commits nothing more.
TEST(Tools, RDuringAGizmoDragCommitsTheDrag) {
  FakeHost host;
  ToolController tools(host);
  addToCurrentHandle(host.state(), std::vector<std::uint32_t>{0, 1, 2}, host.rest().positions);
  const Gizmo g = tools.gizmo();
  const glm::dvec2 onX = 0.5 * (g.centerPx + g.tipPx[0]);
  tools.onCursor(onX.x, onX.y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  ASSERT_EQ(tools.mode(), ToolMode::GizmoMove);
  tools.onCursor(onX.x + 40, onX.y);
  tools.onKey(kKeyR, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Lasso);
  EXPECT_EQ(host.commits, std::vector<std::string>{"move handle"});
  EXPECT_NEAR(host.state().handles[0].transform.translate.x(), 0.5 * g.length, 1e-9);
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  EXPECT_EQ(host.commits, std::vector<std::string>{"move handle"});
  EXPECT_EQ(tools.mode(), ToolMode::Lasso);
}

TEST(Tools, EscapeDropsALassoAndTwoCornersDoNothing) {
  FakeHost host;
  ToolController tools(host);
  tools.onKey(kKeyR, kPress, 0);
  click(tools, {100, 100});
  click(tools, {200, 100});
  tools.onKey(kKeyEnter, kPress, 0);
  EXPECT_TRUE(host.state().region.empty());
  tools.onKey(kKeyR, kPress, 0);
  click(tools, {100, 100});
  tools.onKey(kKeyEscape, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Idle);
  EXPECT_TRUE(host.commits.empty());
}

TEST(Tools, NoGizmoForAnEmptyGroup) {
  FakeHost host;
  ToolController tools(host);
  const std::vector<std::uint32_t> ids = {0, 1, 2};
  addToCurrentHandle(host.state(), ids, host.rest().positions);
  ASSERT_TRUE(tools.gizmo().visible);
  // After N, or an undo that empties the group, the current group has no vertices.
  tools.onKey(kKeyN, kPress, 0);
  ASSERT_TRUE(host.state().handles.back().vertices.empty());
  EXPECT_FALSE(tools.gizmo().visible);
}

TEST(Tools, DraggingARingTurnsAboutItsAxis) {
  FakeHost host;
  ToolController tools(host);
  const std::vector<std::uint32_t> ids = {0, 1, 2};
  addToCurrentHandle(host.state(), ids, host.rest().positions);
  const Gizmo g = tools.gizmo();
  ASSERT_TRUE(g.visible);
  ASSERT_EQ(g.ringPx[2].size(), std::size_t(Gizmo::kRingSegments));
  // Seen along −z the z ring is a circle of 0.8 arrow lengths around the centre.
  const double r = glm::length(g.ringPx[2][0] - g.centerPx);
  EXPECT_NEAR(r, Gizmo::kRingScale * ToolController::kGizmoPixels, 3.0);
  // Grab it down and left of the centre (away from the arrows, and from where the other two
  // rings cross it, on the x and y axes) and drag a quarter turn clockwise on screen, through
  // the left: seen from +z, a turn of −90° about z.
  const double d = r * std::sqrt(0.5);
  const auto quarter = [&](const Gizmo& at) {
    const glm::dvec2 start = at.centerPx + glm::dvec2(-d, d);
    tools.onCursor(start.x, start.y);
    tools.onMouseButton(kMouseLeft, kPress, 0);
    EXPECT_EQ(tools.mode(), ToolMode::GizmoRing);
    EXPECT_EQ(tools.gizmoAxis(), 2);
    const glm::dvec2 mid = at.centerPx + glm::dvec2(-r, 0.0);
    tools.onCursor(mid.x, mid.y);
    const glm::dvec2 end = at.centerPx + glm::dvec2(-d, -d);
    tools.onCursor(end.x, end.y);
    tools.onMouseButton(kMouseLeft, kRelease, 0);
  };
  quarter(g);
  auto& t = host.state().handles[0].transform;
  EXPECT_EQ(t.axis, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(t.degrees, -90.0, 1e-6);
  EXPECT_EQ(host.commits, (std::vector<std::string>{"turn handle"}));
  // After a turn about another axis, the ring's turn composes with it.
  t.axis = Eigen::Vector3d::UnitY();
  t.degrees = 30.0;
  const Eigen::Matrix3d before = t.rotation();
  quarter(tools.gizmo());
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(-0.5 * std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      before;
  EXPECT_LT((t.rotation() - expected).norm(), 1e-9);
}

TEST(Tools, WheelZoomsTowardsThePointUnderTheCursor) {
  FakeHost host;
  ToolController tools(host);
  const glm::dvec3 onMesh(0.8, 0.0, 0.25);  // the tube's front, right of the centre
  const glm::dvec2 cursor = host.pixelOf(onMesh);
  tools.onCursor(cursor.x, cursor.y);
  const auto hit = tools.surfaceAt(cursor);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z, 0.25, 0.01);
  const render::Camera before = host.camera();
  for (int i = 0; i < 5; ++i) tools.onScroll(0, 1);
  // The point stays under the cursor and is nearer.
  EXPECT_NEAR(glm::length(host.pixelOf(hit->point) - cursor), 0.0, 1e-6);
  EXPECT_LT(glm::length(host.camera().eye - hit->point), glm::length(before.eye - hit->point));
  for (int i = 0; i < 5; ++i) tools.onScroll(0, -1);
  EXPECT_NEAR(glm::length(host.camera().eye - before.eye), 0.0, 1e-9);
  EXPECT_NEAR(glm::length(host.camera().target - before.target), 0.0, 1e-9);
}

TEST(Tools, OrbitTurnsAboutThePickedPoint) {
  FakeHost host;
  ToolController tools(host);
  const glm::dvec3 onMesh(0.8, 0.0, 0.25);
  const glm::dvec2 cursor = host.pixelOf(onMesh);
  tools.onCursor(cursor.x, cursor.y);
  tools.onMouseButton(kMouseRight, kPress, 0);
  const glm::dvec3 pivot = tools.orbitPivot();
  EXPECT_NEAR(glm::length(pivot - onMesh), 0.0, 0.02);
  const double distance = glm::length(host.camera().eye - pivot);
  tools.onCursor(cursor.x + 100, cursor.y + 40);
  tools.onMouseButton(kMouseRight, kRelease, 0);
  EXPECT_NEAR(glm::length(host.camera().eye - pivot), distance, 1e-9);
  // Off the mesh the pivot is the centre of the bounding box.
  tools.onCursor(2, 2);
  tools.onMouseButton(kMouseRight, kPress, 0);
  tools.onMouseButton(kMouseRight, kRelease, 0);
  EXPECT_NEAR(glm::length(tools.orbitPivot() - render::boundsOf(host.pose()).center()), 0.0, 1e-12);
}

}  // namespace
}  // namespace engine::ui

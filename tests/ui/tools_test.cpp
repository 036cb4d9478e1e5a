// Selection and the tool state machine, driven by events on the built-in tube at the home view.
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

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
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_PRESS, 0);
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_RELEASE, 0);
}

TEST(Tools, LassoHandlesAndDrag) {
  FakeHost host;
  ToolController tools(host);
  // Lasso x > 1/16 (between two rings of vertices, so perspective cannot move one across).
  const glm::dvec2 a = host.pixelOf({0.0625, 0.6, 0}), b = host.pixelOf({1.4, -0.6, 0});
  tools.onKey(GLFW_KEY_R, GLFW_PRESS, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Lasso);
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) click(tools, p);
  tools.onKey(GLFW_KEY_ENTER, GLFW_PRESS, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Idle);
  const auto& region = host.state().region;
  ASSERT_EQ(region.size(), host.rest().vertexCount());
  for (Eigen::Index v = 0; v < host.rest().positions.rows(); ++v)
    EXPECT_EQ(region[std::size_t(v)] != 0, host.rest().positions(v, 0) > 0.0625) << v;

  // Ctrl-lasso subtracts x > 9/16 again.
  const glm::dvec2 c = host.pixelOf({0.5625, 0.6, 0});
  tools.onKey(GLFW_KEY_R, GLFW_PRESS, GLFW_MOD_CONTROL);
  for (glm::dvec2 p : {c, glm::dvec2(b.x, c.y), b, glm::dvec2(c.x, b.y)}) click(tools, p);
  tools.onKey(GLFW_KEY_SPACE, GLFW_PRESS, 0);
  for (Eigen::Index v = 0; v < host.rest().positions.rows(); ++v) {
    const double x = host.rest().positions(v, 0);
    EXPECT_EQ(region[std::size_t(v)] != 0, x > 0.0625 && x < 0.5625) << v;
  }

  // C + drag over the right end picks its visible vertices only.
  tools.onKey(GLFW_KEY_C, GLFW_PRESS, 0);
  const glm::dvec2 r0 = host.pixelOf({0.99, 0.4, 0}), r1 = host.pixelOf({1.3, -0.4, 0});
  tools.onCursor(r0.x, r0.y);
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_PRESS, 0);
  tools.onCursor(r1.x, r1.y);
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_RELEASE, 0);
  tools.onKey(GLFW_KEY_C, GLFW_RELEASE, 0);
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
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_PRESS, 0);
  EXPECT_EQ(tools.mode(), ToolMode::MoveHandle);
  tools.onCursor(p0.x, p0.y - 50);
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_RELEASE, 0);
  const auto t = host.state().handles[0].transform.translate;
  EXPECT_GT(t.y(), 0.05);
  EXPECT_NEAR(t.x(), 0.0, 1e-9);
  EXPECT_NEAR(t.z(), 0.0, 1e-9);
  EXPECT_EQ(host.commits,
            (std::vector<std::string>{"lasso", "lasso", "add to handle", "move handle"}));

  tools.onKey(GLFW_KEY_Z, GLFW_PRESS, GLFW_MOD_CONTROL);
  tools.onKey(GLFW_KEY_Z, GLFW_PRESS, GLFW_MOD_CONTROL | GLFW_MOD_SHIFT);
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
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_PRESS, 0);
  EXPECT_EQ(tools.mode(), ToolMode::GizmoMove);
  tools.onCursor(onX.x + 40, onX.y);
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_RELEASE, 0);
  const auto& t = host.state().handles[0].transform;
  EXPECT_NEAR(t.translate.x(), 0.5 * g.length, 1e-9);
  EXPECT_EQ(t.translate.y(), 0.0);
  EXPECT_EQ(t.translate.z(), 0.0);
  // Shift-drag on the y arrow turns about y.
  const Gizmo g2 = tools.gizmo();
  const glm::dvec2 onY = 0.5 * (g2.centerPx + g2.tipPx[1]);
  tools.onCursor(onY.x, onY.y);
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_PRESS, GLFW_MOD_SHIFT);
  EXPECT_EQ(tools.mode(), ToolMode::GizmoTurn);
  tools.onCursor(onY.x + 60, onY.y);
  tools.onMouseButton(GLFW_MOUSE_BUTTON_LEFT, GLFW_RELEASE, 0);
  EXPECT_EQ(t.axis, Eigen::Vector3d::UnitY());
  EXPECT_DOUBLE_EQ(t.degrees, 30.0);
  EXPECT_EQ(host.commits, (std::vector<std::string>{"move handle", "turn handle"}));
}

TEST(Tools, EscapeDropsALassoAndTwoCornersDoNothing) {
  FakeHost host;
  ToolController tools(host);
  tools.onKey(GLFW_KEY_R, GLFW_PRESS, 0);
  click(tools, {100, 100});
  click(tools, {200, 100});
  tools.onKey(GLFW_KEY_ENTER, GLFW_PRESS, 0);
  EXPECT_TRUE(host.state().region.empty());
  tools.onKey(GLFW_KEY_R, GLFW_PRESS, 0);
  click(tools, {100, 100});
  tools.onKey(GLFW_KEY_ESCAPE, GLFW_PRESS, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Idle);
  EXPECT_TRUE(host.commits.empty());
}

}  // namespace
}  // namespace engine::ui

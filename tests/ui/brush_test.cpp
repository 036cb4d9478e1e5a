// The brush: covering a stroke's pixels, painting the region and the handles through the tool
// state machine on the built-in tube at the home view, one undo entry per stroke.
#include <gtest/gtest.h>

#include <algorithm>

#include "arap/generate.hpp"
#include "arap/scenario.hpp"
#include "engine/ui/edit_state.hpp"
#include "engine/ui/keys.hpp"
#include "engine/ui/selection.hpp"
#include "engine/ui/tools.hpp"

namespace engine::ui {
namespace {

TEST(Selection, SegmentCoversACapsuleOfVisibleVertices) {
  ScreenPoints points;
  points.pixels = {{0, 0, 0.5},  {10, 4, 0.5}, {10, 6, 0.5}, {26, 0, 0.5},
                   {-5, 0, 0.5}, {-6, 0, 0.5}, {5, 0, 0.5},  {5, 0, 0.5}};
  points.inFront = {1, 1, 1, 1, 1, 1, 1, 0};
  // A dab: the disc of radius 5 about the origin, border included.
  EXPECT_EQ(verticesNearSegment(points, {}, {0, 0}, {0, 0}, 5.0),
            (std::vector<std::uint32_t>{0, 4, 6}));
  // Dragged to (20, 0): the capsule; (10, 6) is past its side, (26, 0) past its round end.
  EXPECT_EQ(verticesNearSegment(points, {}, {0, 0}, {20, 0}, 5.0),
            (std::vector<std::uint32_t>{0, 1, 4, 6}));
  // Either direction covers the same pixels; hidden vertices are left out.
  const std::vector<std::uint8_t> visible = {1, 0, 1, 1, 1, 1, 1, 1};
  EXPECT_EQ(verticesNearSegment(points, visible, {20, 0}, {0, 0}, 5.0),
            (std::vector<std::uint32_t>{0, 4, 6}));
}

TEST(EditState, RemoveFromHandlesDropsEmptiedGroupsAndMovesPivots) {
  const arap::Mesh tube = arap::makeTube(8, 4);
  EditState s;
  const std::vector<std::uint32_t> first = {0, 1, 2}, second = {8, 9};
  addToCurrentHandle(s, first, tube.positions);
  newHandleGroup(s);
  addToCurrentHandle(s, second, tube.positions);
  ASSERT_EQ(s.handles.size(), 2u);
  ASSERT_EQ(s.currentHandle, 1);
  // Out of the first group: what is left, with its pivot at the rest centroid of what is left.
  const std::vector<std::uint32_t> some = {0, 1, 9000};
  removeFromHandles(s, some, tube.positions);
  ASSERT_EQ(s.handles.size(), 2u);
  EXPECT_EQ(s.handles[0].vertices, (std::vector<std::uint32_t>{2}));
  EXPECT_TRUE(s.handles[0].transform.pivot.isApprox(tube.positions.row(2).transpose()));
  // Emptying the first group removes it; the current index follows the second.
  const std::vector<std::uint32_t> last = {2};
  removeFromHandles(s, last, tube.positions);
  ASSERT_EQ(s.handles.size(), 1u);
  EXPECT_EQ(s.handles[0].vertices, second);
  EXPECT_EQ(s.currentHandle, 0);
  // Emptying the current group leaves none current.
  removeFromHandles(s, second, tube.positions);
  EXPECT_TRUE(s.handles.empty());
  EXPECT_EQ(s.currentHandle, -1);
}

/// A host over the rest pose of the tube, counting preview updates and recording commits.
class BrushHost : public ToolHost {
 public:
  BrushHost() : mesh_(arap::makeTube(32, 16)) { homeView(); }
  render::Camera& camera() override { return camera_; }
  void homeView() override {
    camera_ = render::homeView(render::boundsOf(mesh_.positions), 640, 400);
  }
  const arap::Mesh& rest() const override { return mesh_; }
  const arap::Positions& pose() const override { return mesh_.positions; }
  EditState& state() override { return state_; }
  void stateChanged() override { ++changes; }
  void selectionChanged() override { ++previews; }
  void commit(const std::string& name, const EditState& before, const arap::Positions&) override {
    commits.push_back(name);
    befores.push_back(before);
  }
  void undo() override { commits.push_back("undo"); }
  void redo() override { commits.push_back("redo"); }

  glm::dvec2 pixelOf(const glm::dvec3& p) const { return glm::dvec2(camera_.project(p)); }
  glm::dvec2 pixelOf(Eigen::Index v) const {
    return pixelOf({mesh_.positions(v, 0), mesh_.positions(v, 1), mesh_.positions(v, 2)});
  }
  std::size_t regionCount() const {
    return std::size_t(std::count(state_.region.begin(), state_.region.end(), 1));
  }

  std::vector<std::string> commits;
  std::vector<EditState> befores;
  int changes = 0, previews = 0;

 private:
  arap::Mesh mesh_;
  render::Camera camera_;
  EditState state_;
};

/// Presses at `from`, moves to `to` in `steps` events, releases.
void stroke(ToolController& tools, glm::dvec2 from, glm::dvec2 to, int mods = 0, int steps = 8) {
  tools.onCursor(from.x, from.y);
  tools.onMouseButton(kMouseLeft, kPress, mods);
  for (int i = 1; i <= steps; ++i) {
    const glm::dvec2 p = from + (to - from) * (double(i) / steps);
    tools.onCursor(p.x, p.y);
  }
  tools.onMouseButton(kMouseLeft, kRelease, mods);
}

/// Distance from p to the segment ab.
double toSegment(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
  const glm::dvec2 ab = b - a;
  const double s = glm::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + s * ab));
}

TEST(Brush, AStrokePaintsTheVisibleRegionAsOneUndoStep) {
  BrushHost host;
  ToolController tools(host);
  tools.onKey(kKeyB, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Brush);
  EXPECT_TRUE(tools.brushOn());
  tools.setBrushRadius(30);
  // Along the tube's front, across its middle.
  const glm::dvec2 a = host.pixelOf({-0.6, 0.0, 0.25}), b = host.pixelOf({0.6, 0.0, 0.25});
  const double radius = tools.brushRadius();
  stroke(tools, a, b);
  EXPECT_EQ(tools.mode(), ToolMode::Brush);
  ASSERT_EQ(host.commits, (std::vector<std::string>{"brush: region"}));
  EXPECT_TRUE(host.befores[0].region.empty());  // the whole stroke undoes at once
  EXPECT_GT(host.previews, 1);                  // drawn as it went
  EXPECT_EQ(host.changes, 0);                   // the solver waits for the commit
  const auto& p = host.rest().positions;
  ASSERT_EQ(host.state().region.size(), host.rest().vertexCount());
  std::size_t near = 0;
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const double d = toSegment(host.pixelOf(v), a, b);
    const bool painted = host.state().region[std::size_t(v)] != 0;
    if (painted) {
      EXPECT_LE(d, radius + 1e-9) << v;
      EXPECT_GT(p(v, 2), 0.0) << "hidden vertex " << v << " painted";
    }
    // Front vertices well inside the stroke are all painted.
    if (p(v, 2) > 0.2 && d < radius - 1) {
      ++near;
      EXPECT_TRUE(painted) << v;
    }
  }
  EXPECT_GT(near, 20u);
  const std::size_t painted = host.regionCount();

  // Ctrl: a shorter stroke over the left half takes vertices out again.
  const glm::dvec2 c = host.pixelOf({-0.6, 0.0, 0.25}), d = host.pixelOf({-0.1, 0.0, 0.25});
  stroke(tools, c, d, kModControl);
  ASSERT_EQ(host.commits.back(), "brush: out of the region");
  const std::size_t left = host.regionCount();
  EXPECT_GT(left, 0u);
  EXPECT_LT(left, painted);
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    if (toSegment(host.pixelOf(v), c, d) <= radius) {
      EXPECT_EQ(host.state().region[std::size_t(v)], 0) << v;
    }
  }

  // A press and release without moving is one dab; on the background it changes nothing.
  const std::size_t commits = host.commits.size();
  stroke(tools, {5, 5}, {5, 5}, 0, 0);
  EXPECT_EQ(host.commits.size(), commits);
}

TEST(Brush, ErasingWithoutARegionFixesNothing) {
  BrushHost host;
  ToolController tools(host);
  tools.onKey(kKeyB, kPress, 0);
  tools.onKey(kKeyLeftControl, kPress, kModControl);
  EXPECT_TRUE(tools.brushAction().erase);
  stroke(tools, host.pixelOf({-0.5, 0.0, 0.25}), host.pixelOf({0.5, 0.0, 0.25}));
  tools.onKey(kKeyLeftControl, kRelease, 0);
  EXPECT_TRUE(host.state().region.empty());
  EXPECT_TRUE(host.commits.empty());
}

TEST(Brush, HoldingCPaintsTheHandleAndCtrlCTakesItOut) {
  BrushHost host;
  ToolController tools(host);
  tools.onKey(kKeyB, kPress, 0);
  tools.onKey(kKeyC, kPress, 0);
  EXPECT_TRUE(tools.brushAction().handle);
  stroke(tools, host.pixelOf({0.8, 0.1, 0.25}), host.pixelOf({1.0, -0.1, 0.25}));
  ASSERT_EQ(host.commits, (std::vector<std::string>{"brush: handle"}));
  ASSERT_EQ(host.state().handles.size(), 1u);
  const std::size_t picked = host.state().handles[0].vertices.size();
  EXPECT_GT(picked, 3u);
  for (auto v : host.state().handles[0].vertices) {
    EXPECT_GT(host.rest().positions(v, 0), 0.6) << v;
    EXPECT_GT(host.rest().positions(v, 2), -0.01) << "hidden vertex " << v << " picked";
  }
  EXPECT_TRUE(host.state().region.empty());  // the region is the plain brush's
  // Ctrl+C: a dab over part of it takes those out.
  stroke(tools, host.pixelOf({1.0, -0.1, 0.25}), host.pixelOf({1.0, -0.1, 0.25}), kModControl, 1);
  tools.onKey(kKeyC, kRelease, 0);
  EXPECT_EQ(host.commits.back(), "brush: out of the handles");
  ASSERT_EQ(host.state().handles.size(), 1u);
  EXPECT_LT(host.state().handles[0].vertices.size(), picked);
  // Without C the brush is the region's again.
  EXPECT_FALSE(tools.brushAction().handle);
}

TEST(Brush, EscapeDropsAStrokeAndKeysSizeAndPutAwayTheBrush) {
  BrushHost host;
  ToolController tools(host);
  tools.onKey(kKeyB, kPress, 0);
  const glm::dvec2 a = host.pixelOf({-0.5, 0.0, 0.25}), b = host.pixelOf({0.5, 0.0, 0.25});
  tools.onCursor(a.x, a.y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  tools.onCursor(b.x, b.y);
  EXPECT_EQ(tools.mode(), ToolMode::BrushStroke);
  EXPECT_GT(host.regionCount(), 0u);
  tools.onKey(kKeyEscape, kPress, 0);  // mid-stroke: dropped, the brush stays in hand
  EXPECT_EQ(tools.mode(), ToolMode::Brush);
  EXPECT_TRUE(host.state().region.empty());
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  EXPECT_TRUE(host.commits.empty());

  // ] and [ scale the radius by kBrushStep; held keys repeat; the limits hold.
  const double r = tools.brushRadius();
  tools.onKey(kKeyRightBracket, kPress, 0);
  EXPECT_DOUBLE_EQ(tools.brushRadius(), r * ToolController::kBrushStep);
  tools.onKey(kKeyLeftBracket, kPress, 0);
  tools.onKey(kKeyLeftBracket, kRepeat, 0);
  EXPECT_DOUBLE_EQ(tools.brushRadius(), r / ToolController::kBrushStep);
  for (int i = 0; i < 100; ++i) tools.onKey(kKeyLeftBracket, kRepeat, 0);
  EXPECT_EQ(tools.brushRadius(), ToolController::kMinBrushRadius);
  tools.setBrushRadius(1e6);
  EXPECT_EQ(tools.brushRadius(), ToolController::kMaxBrushRadius);

  // Undo works between strokes; ESC, then B, put the brush away and take it up again.
  tools.onKey(kKeyZ, kPress, kModControl);
  EXPECT_EQ(host.commits, (std::vector<std::string>{"undo"}));
  tools.onKey(kKeyEscape, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Idle);
  tools.onKey(kKeyB, kPress, 0);
  tools.onKey(kKeyB, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Idle);
  // R from the brush starts a lasso; B from a lasso drops it for the brush.
  tools.onKey(kKeyB, kPress, 0);
  tools.onKey(kKeyR, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Lasso);
  tools.onKey(kKeyB, kPress, 0);
  EXPECT_EQ(tools.mode(), ToolMode::Brush);
  EXPECT_TRUE(tools.lassoCorners().empty());
}

}  // namespace
}  // namespace engine::ui

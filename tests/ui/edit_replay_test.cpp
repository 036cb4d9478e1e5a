// `arap edit --replay` end to end: a scripted lasso, handle pick and drag on the built-in tube,
// checked against `arap deform` of the saved scenario, undo, and a golden screenshot. Click
// positions come from the home view of the mesh alone. Without DISPLAY the editor runs under
// xvfb-run.
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/render/camera.hpp"
#include "engine/render/png.hpp"
#include "engine/ui/script.hpp"
#include "ui/editor_support.hpp"

namespace {

using test::runEditor;
using test::ScriptBuilder;

glm::dvec3 row(const arap::Positions& p, Eigen::Index v) {
  return {p(v, 0), p(v, 1), p(v, 2)};
}

TEST(EditReplay, DragMatchesDeformAndUndoRestores) {
  test::TempDir dir;
  const int w = 1280, h = 800;
  const arap::Mesh tube = arap::makeTube();
  const auto camera = engine::render::homeView(engine::render::boundsOf(tube.positions), w, h);
  const auto px = [&](glm::dvec3 p) { return glm::dvec2(camera.project(p)); };

  ScriptBuilder s;
  // Region: x > -0.2 (the polygon stays inside the centre, clear of the panels).
  s.key("R");
  ++s.frame;
  const glm::dvec2 a = px({-0.2, 0.45, 0}), b{1035, px({0, -0.45, 0}).y};
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) s.click(p);
  s.key("ENTER");
  ++s.frame;
  // Handle: the visible vertices of the right end.
  s.key("C");
  s.move(px({0.85, 0.4, 0}));
  s.button("press");
  ++s.frame;
  s.move({1035, px({0, -0.4, 0}).y});
  ++s.frame;
  s.button("release");
  s.key("C", "release");
  ++s.frame;
  // Drag the upper front vertex of the tube's end ring 80 px up, in four steps (clear of the
  // gizmo's arrows, which run right and up from the group's centre).
  Eigen::Index grab = 0;
  double best = 1e9;
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v) {
    if (tube.positions(v, 0) < 0.999) continue;
    const double d = std::hypot(tube.positions(v, 1) - 0.1768, tube.positions(v, 2) - 0.1768);
    if (d < best) best = d, grab = v;
  }
  const glm::dvec2 g = px(row(tube.positions, grab));
  s.file("save_mesh", dir / "before.obj");
  s.move(g);
  s.button("press");
  ++s.frame;
  for (int i = 1; i <= 4; ++i, ++s.frame) s.move(g - glm::dvec2(0, 20.0 * i));
  s.button("release");
  ++s.frame;
  s.events.push_back({{"frame", s.frame}, {"type", "converge"}, {"iterations", 3000}});
  s.file("save_mesh", dir / "edited.obj");
  s.file("save_scenario", dir / "edited.json");
  ++s.frame;
  s.key("Z", "press", {"control"});
  s.file("save_mesh", dir / "undone.obj");
  ++s.frame;
  s.events.push_back({{"frame", s.frame}, {"type", "quit"}});
  test::writeText(dir / "script.json", s.json(w, h));

  auto r = runEditor("--replay '" + (dir / "script.json").string() + "'");
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;

  auto scenario = arap::loadScenario(dir / "edited.json");
  ASSERT_TRUE(scenario) << scenario.error().message;
  ASSERT_EQ(scenario->constraints.handles.size(), 1u);
  EXPECT_GT(scenario->constraints.handles[0].transform.translate.y(), 0.05);
  EXPECT_FALSE(scenario->constraints.fixed.empty());

  auto d =
      test::runCli("deform '" + (dir / "edited.json").string() +
                   "' --backend cpu --iterations 3000 -o '" + (dir / "ref.obj").string() + "'");
  ASSERT_EQ(d.status, 0) << d.err;
  auto edited = arap::readMesh(dir / "edited.obj");
  auto ref = arap::readMesh(dir / "ref.obj");
  ASSERT_TRUE(edited && ref);
  ASSERT_EQ(edited->positions.rows(), tube.positions.rows());
  // The saved scenario reproduces the screen: run until it stops (no fixed "iterations" in
  // the file; here a fixed, large count on both sides), the same mesh within 1e-6 of the
  // diagonal.
  EXPECT_EQ(test::readText(dir / "edited.json").find("\"iterations\""), std::string::npos);
  const double diag = arap::boundingBoxDiagonal(tube.positions);
  EXPECT_LT((edited->positions - ref->positions).cwiseAbs().maxCoeff(), 1e-6 * diag);
  // It did deform, and the fixed vertices stayed at rest.
  EXPECT_GT((edited->positions - tube.positions).cwiseAbs().maxCoeff(), 0.05);
  for (auto v : scenario->constraints.fixed)
    EXPECT_EQ(edited->positions.row(v), tube.positions.row(v)) << v;
  // Undo of the drag puts the pose back exactly.
  EXPECT_TRUE(test::readText(dir / "undone.obj") == test::readText(dir / "before.obj"));
}

TEST(EditReplay, ScreenshotMatchesGolden) {
  test::TempDir dir;
  const int w = 320, h = 200;
  const arap::Mesh tube = arap::makeTube();
  const auto camera = engine::render::homeView(engine::render::boundsOf(tube.positions), w, h);
  const auto px = [&](glm::dvec3 p) { return glm::dvec2(camera.project(p)); };
  ScriptBuilder s;
  s.key("TAB");  // panels off: the picture is the mesh and its colours
  s.key("R");
  ++s.frame;
  const glm::dvec2 a = px({0.2, 0.5, 0}), b = px({1.3, -0.5, 0});
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) s.click(p);
  s.key("ENTER");
  s.frame += 2;
  s.file("screenshot", dir / "shot.png");
  ++s.frame;
  s.events.push_back({{"frame", s.frame}, {"type", "quit"}});
  test::writeText(dir / "script.json", s.json(w, h));
  auto r = runEditor("--replay '" + (dir / "script.json").string() + "'");
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;

  auto shot = engine::render::readPng(dir / "shot.png");
  ASSERT_TRUE(shot) << shot.error().message;
  const std::filesystem::path goldenPath =
      std::filesystem::path(ARAP_UI_GOLDEN_DIR) / "tube_region_320x200.png";
  auto golden = engine::render::readPng(goldenPath);
  if (!golden) {
    std::filesystem::copy_file(dir / "shot.png", "tube_region_320x200.png",
                               std::filesystem::copy_options::overwrite_existing);
    FAIL() << "no golden at " << goldenPath << "; wrote tube_region_320x200.png to look at";
  }
  ASSERT_EQ(shot->width, golden->width);
  ASSERT_EQ(shot->height, golden->height);
  std::size_t off = 0;
  double sum = 0;
  engine::render::RgbaImage diff = *shot;
  for (std::size_t i = 0; i < shot->pixels.size(); i += 4) {
    int worst = 0;
    for (int c = 0; c < 3; ++c) {
      const int d = std::abs(int(shot->pixels[i + c]) - int(golden->pixels[i + c]));
      worst = std::max(worst, d);
      sum += d;
    }
    off += worst > 24;
    diff.pixels[i] = diff.pixels[i + 1] = diff.pixels[i + 2] =
        std::uint8_t(std::min(255, worst * 4));
    diff.pixels[i + 3] = 255;
  }
  const double mean = sum / double(shot->pixels.size() / 4 * 3);
  const double fraction = double(off) / double(shot->pixels.size() / 4);
  if (mean > 1.5 || fraction > 0.01)
    (void)engine::render::writePng("tube_region_320x200_diff.png", diff);
  EXPECT_LE(mean, 1.5);
  EXPECT_LE(fraction, 0.01);
}

TEST(EditReplay, ScenarioOpensAndSolvesLikeDeform) {
  ARAP_REQUIRE_SHARED();
  test::TempDir dir;
  const auto scenario = test::sharedDir() / "scenarios" / "bar1_bend.json";
  ScriptBuilder s;
  s.events.push_back({{"frame", 1}, {"type", "converge"}, {"iterations", 300}});
  s.frame = 1;
  s.file("save_mesh", dir / "edit.obj");
  s.events.push_back({{"frame", 2}, {"type", "quit"}});
  test::writeText(dir / "script.json", s.json(320, 200));
  // No iterations of its own per frame: the editor runs exactly the 300 of the script.
  std::string args = "--iterations 0 --replay '" + (dir / "script.json").string() + "' '";
  args += scenario.string();
  args += "'";
  auto r = runEditor(args);
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;
  // Plain iterations on both sides (the editor's converge event does not accelerate).
  auto d = test::runCli("deform '" + scenario.string() +
                        "' --backend cpu --accel none --iterations 300 -o '" +
                        (dir / "ref.obj").string() + "'");
  ASSERT_EQ(d.status, 0) << d.err;
  auto edited = arap::readMesh(dir / "edit.obj");
  auto ref = arap::readMesh(dir / "ref.obj");
  ASSERT_TRUE(edited && ref);
  ASSERT_EQ(edited->positions.rows(), ref->positions.rows());
  const double diag = arap::boundingBoxDiagonal(ref->positions);
  // The same iterations; deform runs them through arap::Session, whose arithmetic differs in
  // the last digits.
  EXPECT_LT((edited->positions - ref->positions).cwiseAbs().maxCoeff(), 1e-7 * diag);
}

TEST(EditReplay, RecordWritesTheEventsItWasGiven) {
  test::TempDir dir;
  ScriptBuilder s;
  s.key("R");
  s.click({120, 80});
  s.click({200, 80});
  s.click({160, 150});
  s.key("ESCAPE");
  s.events.push_back({{"frame", s.frame}, {"type", "scroll"}, {"dx", 0}, {"dy", 1}});
  ++s.frame;
  s.events.push_back({{"frame", s.frame}, {"type", "quit"}});
  test::writeText(dir / "script.json", s.json(320, 200));
  auto r = runEditor("--replay '" + (dir / "script.json").string() + "' --record '" +
                     (dir / "recorded.json").string() + "'");
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;
  auto given = engine::ui::loadScript(dir / "script.json");
  auto recorded = engine::ui::loadScript(dir / "recorded.json");
  ASSERT_TRUE(given && recorded) << (recorded ? "" : recorded.error().message);
  EXPECT_EQ(recorded->width, 320u);
  ASSERT_EQ(recorded->events.size(), given->events.size());
  for (std::size_t i = 0; i < given->events.size(); ++i) {
    const auto& a = given->events[i];
    const auto& b = recorded->events[i];
    EXPECT_EQ(a.frame, b.frame) << i;
    EXPECT_EQ(a.type, b.type) << i;
    EXPECT_EQ(a.key, b.key) << i;
    EXPECT_EQ(a.button, b.button) << i;
    EXPECT_EQ(a.action, b.action) << i;
    EXPECT_EQ(a.x, b.x) << i;
    EXPECT_EQ(a.y, b.y) << i;
  }
}

}  // namespace

namespace {

TEST(EditCli, BadInputExitsWithTwoAndOneLine) {
  auto missing = test::runCli("edit /nonexistent/mesh.obj");
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("error: /nonexistent/mesh.obj"), std::string::npos) << missing.err;
  auto window = test::runCli("edit --window 12x");
  EXPECT_EQ(window.status, 2);
  EXPECT_NE(window.err.find("--window"), std::string::npos) << window.err;
  test::TempDir dir;
  test::writeText(dir / "bad.json", R"({"events":[{"frame":0,"type":"jump"}]})");
  auto script = test::runCli("edit --replay '" + (dir / "bad.json").string() + "'");
  EXPECT_EQ(script.status, 2);
  EXPECT_NE(script.err.find("unknown type \"jump\""), std::string::npos) << script.err;
}

}  // namespace

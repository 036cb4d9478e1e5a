// Replays of the brush, the wireframe of the deformed mesh and the screenshot button on the
// built-in tube, in a window (under Xvfb when there is no DISPLAY). Positions come from the
// home view of the mesh alone.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/render/camera.hpp"
#include "engine/render/png.hpp"
#include "ui/editor_support.hpp"

namespace {

namespace fs = std::filesystem;
using test::Difference;
using test::difference;
using test::Json;
using test::runEditor;
using test::ScriptBuilder;

#define RUN_REPLAY(result, dir, builder, w, h, extra)                                        \
  test::writeText((dir) / "script.json", (builder).json((w), (h)));                          \
  auto result = runEditor("--replay '" + ((dir) / "script.json").string() + "' " + (extra)); \
  if (result.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";             \
  ASSERT_EQ(result.status, 0) << result.err

/// A left-button stroke from a to b in `steps` frames, pressed and released with `mods`.
void stroke(ScriptBuilder& s, glm::dvec2 a, glm::dvec2 b, Json mods = Json::array(),
            int steps = 4) {
  const auto button = [&](const char* action) {
    s.events.push_back({{"frame", s.frame},
                        {"type", "mouse_button"},
                        {"button", "left"},
                        {"action", action},
                        {"mods", mods}});
  };
  s.move(a);
  button("press");
  ++s.frame;
  for (int i = 1; i <= steps; ++i, ++s.frame) s.move(a + (b - a) * (double(i) / steps));
  button("release");
  ++s.frame;
}

void tap(ScriptBuilder& s, const std::string& key, Json mods = nullptr) {
  s.key(key, "press", mods);
  s.key(key, "release", mods);
  ++s.frame;
}

std::vector<std::uint8_t> regionOf(const arap::Scenario& s, std::size_t n) {
  std::vector<std::uint8_t> region(n, 1);
  for (auto v : s.constraints.fixed) region[v] = 0;
  return region;
}

TEST(EditToolsReplay, BrushPaintsVisibleVerticesCtrlErasesOneUndoStepEach) {
  test::TempDir dir;
  const int w = 640, h = 480;
  const arap::Mesh tube = arap::makeTube();
  const std::size_t n = tube.vertexCount();
  const auto camera = engine::render::homeView(engine::render::boundsOf(tube.positions), w, h);
  const auto px = [&](glm::dvec3 p) { return glm::dvec2(camera.project(p)); };
  ScriptBuilder s;
  tap(s, "TAB");  // no panels: the whole window is the mesh's
  tap(s, "B");
  tap(s, "RIGHT_BRACKET");  // 20 px → 25 px
  // Along the front of the tube, across its middle.
  stroke(s, px({-0.6, 0, 0.25}), px({0.6, 0, 0.25}));
  s.file("save_scenario", dir / "painted.json");
  ++s.frame;
  // Ctrl held: the left part out again.
  s.key("LEFT_CONTROL", "press", {"control"});
  stroke(s, px({-0.6, 0, 0.25}), px({-0.1, 0, 0.25}), {"control"});
  s.key("LEFT_CONTROL", "release");
  ++s.frame;
  s.file("save_scenario", dir / "erased.json");
  ++s.frame;
  tap(s, "Z", {"control"});
  s.file("save_scenario", dir / "undone.json");
  ++s.frame;
  // C held: the right end into a handle.
  s.key("C");
  stroke(s, px({0.85, 0.1, 0.25}), px({1.0, -0.1, 0.25}));
  s.key("C", "release");
  ++s.frame;
  s.file("save_scenario", dir / "handle.json");
  ++s.frame;
  s.quit();
  RUN_REPLAY(r, dir, s, w, h, "");

  auto painted = arap::loadScenario(dir / "painted.json");
  auto erased = arap::loadScenario(dir / "erased.json");
  auto undone = arap::loadScenario(dir / "undone.json");
  auto handle = arap::loadScenario(dir / "handle.json");
  ASSERT_TRUE(painted && erased && undone && handle) << r.err;
  const auto region = regionOf(*painted, n);
  const auto count = [](const std::vector<std::uint8_t>& m) {
    return std::size_t(std::count(m.begin(), m.end(), 1));
  };
  // The stroke made a region of the front vertices it passed over, and fixed the rest.
  ASSERT_FALSE(painted->constraints.fixed.empty());
  const std::size_t paintedCount = count(region);
  EXPECT_GT(paintedCount, 50u);
  for (std::size_t v = 0; v < n; ++v) {
    if (!region[v]) continue;
    const auto p = tube.positions.row(Eigen::Index(v));
    EXPECT_GT(p(2), 0.0) << "hidden vertex " << v << " painted";
    EXPECT_LT(std::abs(p(0)), 0.75) << v;
  }
  // Ctrl took some out, and one undo put back the whole stroke.
  const std::size_t erasedCount = count(regionOf(*erased, n));
  EXPECT_GT(erasedCount, 0u);
  EXPECT_LT(erasedCount, paintedCount);
  EXPECT_EQ(undone->constraints.fixed, painted->constraints.fixed);
  EXPECT_NE(r.err.find("undid: brush: out of the region"), std::string::npos) << r.err;
  // With C the brush painted a handle of the right end's front.
  ASSERT_EQ(handle->constraints.handles.size(), 1u);
  const auto& ids = handle->constraints.handles[0].vertices;
  EXPECT_GT(ids.size(), 3u);
  for (auto v : ids) {
    EXPECT_GT(tube.positions(v, 0), 0.7) << v;
    EXPECT_GT(tube.positions(v, 2), -0.01) << "hidden vertex " << v << " picked";
  }
}

TEST(EditToolsReplay, WireframeOfTheMeshTogglesWithLAndTheCheckbox) {
  test::TempDir dir;
  const int w = 640, h = 480;
  ScriptBuilder s;
  s.key("TAB");  // the mesh alone
  s.move({-20, -20});
  s.frame += 4;  // at rest: full-quality frames
  s.file("screenshot", dir / "plain.png");
  ++s.frame;
  tap(s, "L");
  s.frame += 4;
  s.file("screenshot", dir / "wire.png");
  ++s.frame;
  tap(s, "L");
  s.frame += 4;
  s.file("screenshot", dir / "off.png");
  ++s.frame;
  // The toolbox's checkbox does what L does; at this height its section starts closed.
  tap(s, "TAB");
  s.frame += 2;
  s.clickWidget("View");
  s.clickWidget("wireframe");
  tap(s, "TAB");
  s.move({-20, -20});
  s.frame += 4;
  s.file("screenshot", dir / "checkbox.png");
  ++s.frame;
  s.quit();
  RUN_REPLAY(r, dir, s, w, h, "");

  auto plain = engine::render::readPng(dir / "plain.png");
  auto wire = engine::render::readPng(dir / "wire.png");
  auto off = engine::render::readPng(dir / "off.png");
  auto checkbox = engine::render::readPng(dir / "checkbox.png");
  ASSERT_TRUE(plain && wire && off && checkbox) << r.err;
  ASSERT_EQ(wire->width, std::uint32_t(w));
  // The edges darken a good part of the mesh; the same picture again once off.
  const Difference lines = difference(*plain, *wire);
  EXPECT_GT(lines.pixels, std::size_t(w * h / 100)) << "wireframe pixels";
  EXPECT_LT(lines.luminance, 0.0);
  EXPECT_LT(difference(*plain, *off).pixels, 20u);
  EXPECT_LT(difference(*wire, *checkbox).pixels, 20u);
}

TEST(EditToolsReplay, ScreenshotButtonAndF12WriteNumberedPngsOfTheView) {
  test::TempDir dir;
  const int w = 1280, h = 800;  // the toolbox whole, down to the scenario path
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", arap::makeTube()));
  // A file in the way of the first name: kept as it is, the next number is used.
  test::writeText(dir / "tube_screenshot_001.png", "not a png");
  ScriptBuilder s;
  s.frame = 2;
  s.clickWidget("Screenshot (F12)");
  s.move({-20, -20});
  tap(s, "F12");
  s.frame += 3;
  // Beside a scenario path in a folder that is not there: the error, and the editor goes on.
  s.typeInto("scenario path", "/nonexistent-arap-folder/edit.json");
  ++s.frame;  // ImGui's text-input flag lags the field by two frames
  s.move({-20, -20});
  tap(s, "F12");
  s.frame += 3;
  tap(s, "TAB");
  s.frame += 3;
  s.file("screenshot", dir / "panels_off.png");
  ++s.frame;
  s.quit();
  std::string mesh = "'";
  mesh += (dir / "tube.obj").string();
  mesh += "'";
  RUN_REPLAY(r, dir, s, w, h, mesh);

  EXPECT_EQ(test::readText(dir / "tube_screenshot_001.png"), "not a png");
  for (const char* name : {"tube_screenshot_002.png", "tube_screenshot_003.png"})
    EXPECT_NE(r.err.find("saved screenshot " + (dir / name).string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("screenshot: /nonexistent-arap-folder/edit_screenshot_001.png"),
            std::string::npos)
      << r.err;
  // Nothing else was written: no temporary left behind, no fourth picture.
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir.path()))
    names.insert(entry.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"panels_off.png", "script.json", "tube.obj",
                                          "tube_screenshot_001.png", "tube_screenshot_002.png",
                                          "tube_screenshot_003.png"}));
  // Each is the window's size and shows the view as with the panels hidden (TAB), above the
  // status line (which the screenshot leaves out, and which tells what happened here).
  auto reference = engine::render::readPng(dir / "panels_off.png");
  ASSERT_TRUE(reference);
  for (const char* name : {"tube_screenshot_002.png", "tube_screenshot_003.png"}) {
    auto shot = engine::render::readPng(dir / name);
    ASSERT_TRUE(shot) << name << ": " << shot.error().message;
    EXPECT_EQ(shot->width, std::uint32_t(w));
    EXPECT_EQ(shot->height, std::uint32_t(h));
    EXPECT_LT(difference(*shot, *reference, h - 30).pixels, std::size_t(w * h / 500)) << name;
  }
}

}  // namespace

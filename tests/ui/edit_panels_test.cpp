// Replays that use the panels and the window as a person would: toolbox widgets (a combo, text
// fields, buttons), Ctrl+S, a dropped file, the wheel, and a lasso in a small window. Widgets
// are found by label (the replay moves the mouse to where the panels drew them).
#include <cmath>
#include <filesystem>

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

using test::Json;
using test::runEditor;
using test::ScriptBuilder;

glm::dvec2 pixelOf(const engine::render::Camera& camera, glm::dvec3 p) {
  return glm::dvec2(camera.project(p));
}

/// Runs a script; skips the test where no X server can be had.
#define RUN_REPLAY(result, dir, builder, w, h, extra)                                        \
  test::writeText((dir) / "script.json", (builder).json((w), (h)));                          \
  auto result = runEditor("--replay '" + ((dir) / "script.json").string() + "' " + (extra)); \
  if (result.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";             \
  ASSERT_EQ(result.status, 0) << result.err

TEST(EditPanels, ToolboxChangesWeightsSavesAndUndoes) {
  test::TempDir dir;
  const int w = 1280, h = 800;
  const arap::Mesh tube = arap::makeTube();
  const auto camera = engine::render::homeView(engine::render::boundsOf(tube.positions), w, h);
  ScriptBuilder s;
  // Region x > −0.2 and a handle at the right end, as in EditReplay.
  s.key("R");
  ++s.frame;
  const glm::dvec2 a = pixelOf(camera, {-0.2, 0.45, 0}), b{1035, pixelOf(camera, {0, -0.45, 0}).y};
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) s.click(p);
  s.key("ENTER");
  ++s.frame;
  s.key("C");
  s.move(pixelOf(camera, {0.85, 0.4, 0}));
  s.button("press");
  ++s.frame;
  s.move({1035, pixelOf(camera, {0, -0.4, 0}).y});
  ++s.frame;
  s.button("release");
  s.key("C", "release");
  s.frame += 2;
  // The paths to save to, typed into the toolbox's fields.
  s.typeInto("scenario path", (dir / "toolbox.json").string());
  s.typeInto("mesh path", (dir / "toolbox.obj").string());
  // Weights through the combo: open it, pick "uniform".
  s.clickWidget("weights");
  s.clickWidget("weights/uniform");
  s.file("save_mesh", dir / "before.obj");
  // Drag the handle up by its top vertex (clear of the gizmo's arrows and rings).
  const glm::dvec2 grab = pixelOf(camera, {1.0, 0.25, 0.0});
  s.move(grab);
  s.button("press");
  ++s.frame;
  for (int i = 1; i <= 4; ++i, ++s.frame) s.move(grab - glm::dvec2(0, 20.0 * i));
  s.button("release");
  s.frame += 2;
  // Save both through the toolbox's buttons.
  s.clickWidget("Save scenario");
  s.clickWidget("Save mesh");
  s.file("save_mesh", dir / "edited.obj");
  ++s.frame;
  // Undo through the button.
  s.clickWidget("Undo");
  s.file("save_mesh", dir / "undone.obj");
  ++s.frame;
  s.quit();
  RUN_REPLAY(r, dir, s, w, h, "--iterations 8");

  auto scenario = arap::loadScenario(dir / "toolbox.json");
  ASSERT_TRUE(scenario) << scenario.error().message << "\n" << r.err;
  EXPECT_EQ(scenario->weights, arap::WeightType::Uniform);
  ASSERT_EQ(scenario->constraints.handles.size(), 1u);
  EXPECT_GT(scenario->constraints.handles[0].transform.translate.y(), 0.05);
  EXPECT_NE(r.err.find("saved " + (dir / "toolbox.json").string()), std::string::npos) << r.err;
  // The mesh saved by the button is the pose on screen at that moment.
  auto saved = arap::readMesh(dir / "toolbox.obj");
  auto edited = arap::readMesh(dir / "edited.obj");
  ASSERT_TRUE(saved && edited) << r.err;
  EXPECT_EQ(saved->positions.rows(), tube.positions.rows());
  EXPECT_GT((saved->positions - tube.positions).cwiseAbs().maxCoeff(), 0.05);
  // Undo took the drag back: the pose before it (which the solver, running on its own thread,
  // may have refined by round-off since).
  auto undone = arap::readMesh(dir / "undone.obj");
  auto before = arap::readMesh(dir / "before.obj");
  ASSERT_TRUE(undone && before);
  EXPECT_LT((undone->positions - before->positions).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NE(r.err.find("undid: move handle"), std::string::npos) << r.err;
}

TEST(EditPanels, LassoInASmallWindowSelects) {
  test::TempDir dir;
  const int w = 640, h = 480;
  const arap::Mesh tube = arap::makeTube();
  const auto camera = engine::render::homeView(engine::render::boundsOf(tube.positions), w, h);
  ScriptBuilder s;
  s.frame = 2;  // the panels have been drawn once
  s.key("R");
  ++s.frame;
  const glm::dvec2 a = pixelOf(camera, {0.3, 0.45, 0}), b{620, pixelOf(camera, {0, -0.45, 0}).y};
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) s.click(p);
  s.key("ENTER");
  ++s.frame;
  s.file("save_scenario", dir / "lasso.json");
  s.file("screenshot", dir / "small.png");
  ++s.frame;
  s.quit();
  RUN_REPLAY(r, dir, s, w, h, "");
  auto scenario = arap::loadScenario(dir / "lasso.json");
  ASSERT_TRUE(scenario) << scenario.error().message;
  // Everything left of x = 0.25 is fixed, everything right of 0.35 is in the region.
  std::vector<std::uint8_t> fixed(tube.vertexCount(), 0);
  for (auto v : scenario->constraints.fixed) fixed[v] = 1;
  ASSERT_FALSE(scenario->constraints.fixed.empty());
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v) {
    if (tube.positions(v, 0) < 0.25) {
      EXPECT_TRUE(fixed[std::size_t(v)]) << v;
    }
    if (tube.positions(v, 0) > 0.35) {
      EXPECT_FALSE(fixed[std::size_t(v)]) << v;
    }
  }
}

// A window too short for the whole toolbox (it took ~800 px, and scrolled below), where one
// section fits at a time: each is opened by its header, and its widgets are then on screen to
// be clicked (a replay stops with an error on a widget it cannot see). The saved files show
// that the clicks landed.
TEST(EditPanels, EveryToolboxSectionIsReachableInAShortWindow) {
  test::TempDir dir;
  ScriptBuilder s;
  s.frame = 4;  // the sections have settled for the window's height
  s.clickWidget("Files");
  s.typeInto("scenario path", (dir / "short.json").string());
  ++s.frame;  // ImGui's text-input flag lags the field by two frames
  s.clickWidget("Save scenario");
  s.clickWidget("Solver");
  s.clickWidget("weights");
  s.clickWidget("weights/uniform");
  s.clickWidget("View");
  s.clickWidget("wireframe");
  s.clickWidget("Tools");
  s.clickWidget("Home (F)");
  s.clickWidget("Files");
  s.typeInto("mesh path", (dir / "short.obj").string());
  ++s.frame;
  s.clickWidget("Save mesh");
  s.file("save_scenario", dir / "direct.json");
  ++s.frame;
  s.quit();
  RUN_REPLAY(r, dir, s, 1000, 360, "");  // room for one section beside the headers
  auto saved = arap::loadScenario(dir / "short.json");
  ASSERT_TRUE(saved) << r.err;
  auto after = arap::loadScenario(dir / "direct.json");
  ASSERT_TRUE(after) << r.err;
  EXPECT_EQ(after->weights, arap::WeightType::Uniform);  // the Solver section's combo
  EXPECT_NE(r.err.find("saved " + (dir / "short.json").string()), std::string::npos) << r.err;
  EXPECT_TRUE(arap::readMesh(dir / "short.obj")) << r.err;  // the last Files visit
}

// A small tube as small.obj and its bend scenario as small.json in `dir`; the scenario names an
// iteration count, which a save must leave out.
void writeSmallScenario(const std::filesystem::path& dir, arap::Mesh& small, arap::Scenario& bend) {
  small = arap::makeTube(16, 8);
  ASSERT_TRUE(arap::writeMesh(dir / "small.obj", small));
  bend = arap::makeBendScenario(small);
  bend.mesh = "small.obj";
  test::writeText(dir / "small.json", arap::toJson(bend));
  ASSERT_NE(test::readText(dir / "small.json").find("\"iterations\""), std::string::npos);
}

TEST(EditPanels, ADroppedScenarioOpensAndCtrlSSavesIt) {
  test::TempDir dir;
  arap::Mesh small;
  arap::Scenario bend;
  ASSERT_NO_FATAL_FAILURE(writeSmallScenario(dir.path(), small, bend));
  ScriptBuilder s;
  s.file("drop", dir / "missing.obj");  // an error on the status line; the editor goes on
  ++s.frame;
  s.file("drop", dir / "small.json");
  s.frame += 2;
  s.file("save_mesh", dir / "opened.obj");
  ++s.frame;
  s.key("S", "press", {"control"});
  s.key("S", "release", {"control"});
  s.frame += 2;
  s.quit();
  RUN_REPLAY(r, dir, s, 640, 480, "");
  auto opened = arap::readMesh(dir / "opened.obj");
  ASSERT_TRUE(opened) << r.err;
  EXPECT_EQ(opened->positions.rows(), small.positions.rows());
  EXPECT_NE(r.err.find("opened " + (dir / "small.json").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("missing.obj"), std::string::npos) << r.err;
  // Ctrl+S wrote the scenario back where it came from, as the editor writes one.
  const std::string text = test::readText(dir / "small.json");
  EXPECT_EQ(text.find("\"iterations\""), std::string::npos) << text;
  auto again = arap::loadScenario(dir / "small.json");
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->constraints.fixed, bend.constraints.fixed);
  EXPECT_NE(r.err.find("saved " + (dir / "small.json").string()), std::string::npos) << r.err;
}

// A scenario named on the command line is where Ctrl+S writes, not ./edited.json.
TEST(EditPanels, CtrlSSavesTheScenarioOpenedOnTheCommandLine) {
  test::TempDir dir;
  arap::Mesh small;
  arap::Scenario bend;
  ASSERT_NO_FATAL_FAILURE(writeSmallScenario(dir.path(), small, bend));
  const bool editedBefore = std::filesystem::exists("edited.json");
  ScriptBuilder s;
  s.frame += 2;
  s.key("S", "press", {"control"});
  s.key("S", "release", {"control"});
  s.frame += 2;
  s.quit();
  RUN_REPLAY(r, dir, s, 640, 480, "'" + (dir / "small.json").string() + "'");
  EXPECT_NE(r.err.find("saved " + (dir / "small.json").string()), std::string::npos) << r.err;
  // Rewritten as the editor writes a scenario (without the shared files' "iterations").
  const std::string text = test::readText(dir / "small.json");
  EXPECT_EQ(text.find("\"iterations\""), std::string::npos) << text;
  auto again = arap::loadScenario(dir / "small.json");
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->constraints.fixed, bend.constraints.fixed);
  if (!editedBefore) {
    EXPECT_FALSE(std::filesystem::exists("edited.json"));
  }
}

// `--backend auto` follows the command-line tools' policy (engine/gpu/backend_policy.hpp): the
// GPU step on a discrete or integrated GPU only, so on lavapipe (a CPU device) the CPU step.
TEST(EditPanels, BackendAutoTakesTheCpuStepOnACpuDevice) {
  test::TempDir dir;
  ScriptBuilder s;
  s.frame += 2;
  s.quit();
  RUN_REPLAY(r, dir, s, 640, 480,
             "--backend auto --profile '" + (dir / "profile.json").string() + "'");
  const auto profile = nlohmann::json::parse(test::readText(dir / "profile.json"));
  const std::string device = profile["device"].get<std::string>();
  const std::string backend = profile["backend"].get<std::string>();
  if (device.find("llvmpipe") == std::string::npos)
    GTEST_SKIP() << "not on lavapipe (" << device << "): auto may take the GPU step";
  EXPECT_EQ(backend, "cpu") << device;
  EXPECT_NE(r.err.find("backend auto: " + device + " runs on the CPU"), std::string::npos) << r.err;
}

/// Pixels that differ from the background picture by more than a little, and how many of
/// them touch the image's border.
struct Coverage {
  std::size_t pixels = 0, border = 0;
};

Coverage coverage(const engine::render::RgbaImage& shot, const engine::render::RgbaImage& bg) {
  Coverage c;
  for (std::uint32_t y = 0; y < shot.height; ++y)
    for (std::uint32_t x = 0; x < shot.width; ++x) {
      const std::size_t i = (std::size_t(y) * shot.width + x) * 4;
      int worst = 0;
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, std::abs(int(shot.pixels[i + k]) - int(bg.pixels[i + k])));
      if (worst <= 24) continue;
      ++c.pixels;
      if (x == 0 || y == 0 || x + 1 == shot.width || y + 1 == shot.height) ++c.border;
    }
  return c;
}

TEST(EditPanels, TenNotchesOutAndInKeepTheMeshWholeOnScreen) {
  test::TempDir dir;
  const int w = 640, h = 480;
  ScriptBuilder s;
  s.key("TAB");  // the mesh alone
  const auto middle = [&](const std::string& action) {
    s.events.push_back(
        {{"frame", s.frame}, {"type", "mouse_button"}, {"button", "middle"}, {"action", action}});
  };
  // The background alone: pan the mesh out of the window, take it, come home.
  s.move({320, 240});
  middle("press");
  ++s.frame;
  s.move({320 + 3000, 240});
  middle("release");
  s.frame += 2;
  s.file("screenshot", dir / "background.png");
  ++s.frame;
  s.key("F");
  s.frame += 2;
  s.file("screenshot", dir / "home.png");
  ++s.frame;
  s.move({400, 260});
  for (int i = 0; i < 10; ++i, ++s.frame) s.scroll(-1);
  s.move({-20, -20});  // off the window: no hover highlight in the pictures
  s.frame += 2;
  s.file("screenshot", dir / "out.png");
  ++s.frame;
  s.move({400, 260});
  for (int i = 0; i < 10; ++i, ++s.frame) s.scroll(1);
  s.move({-20, -20});
  s.frame += 2;
  s.file("screenshot", dir / "back.png");
  ++s.frame;
  s.quit();
  RUN_REPLAY(r, dir, s, w, h, "");
  auto bg = engine::render::readPng(dir / "background.png");
  auto home = engine::render::readPng(dir / "home.png");
  auto out = engine::render::readPng(dir / "out.png");
  auto back = engine::render::readPng(dir / "back.png");
  ASSERT_TRUE(bg && home && out && back);
  const Coverage atHome = coverage(*home, *bg), zoomedOut = coverage(*out, *bg),
                 returned = coverage(*back, *bg);
  EXPECT_GT(atHome.pixels, std::size_t(w * h / 10));
  EXPECT_EQ(atHome.border, 0u);
  // Ten notches out: smaller (0.85^10 ≈ 0.2 of the size), but there and whole.
  EXPECT_GT(zoomedOut.pixels, atHome.pixels / 100);
  EXPECT_LT(zoomedOut.pixels, atHome.pixels / 4);
  EXPECT_EQ(zoomedOut.border, 0u);
  // And back in: the same picture as at home.
  EXPECT_EQ(returned.border, 0u);
  EXPECT_NEAR(double(returned.pixels), double(atHome.pixels), 0.02 * double(atHome.pixels));
}

}  // namespace

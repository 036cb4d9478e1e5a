// A long `arap edit --replay` on a coarse tube in a small window: 5,000 frames that drag a
// handle, undo, redo, undo again and orbit, over and over. The resident memory the profile
// reports once the loop has run a few hundred frames and at the end must stay flat: anything
// kept per frame or per command that is never given back shows here.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/render/camera.hpp"
#include "ui/editor_support.hpp"

namespace {

using test::ScriptBuilder;

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

constexpr int kFrames = 5000;
constexpr int kWarmUp = 300;

TEST(EditMemory, LongReplayKeepsResidentMemoryFlat) {
  // AddressSanitizer holds freed memory in quarantine (256 MiB by default) and never returns
  // it: resident memory then grows by design.
  if (kAddressSanitizer) GTEST_SKIP() << "resident memory under AddressSanitizer says nothing";
  test::TempDir dir;
  const int w = 320, h = 200;
  // A coarse tube (206 vertices): the solve and the render of a frame stay small, so that
  // 5,000 frames take seconds rather than minutes on two cores.
  const arap::Mesh tube = arap::makeTube(16, 12);
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", tube));
  const auto camera = engine::render::homeView(engine::render::boundsOf(tube.positions), w, h);
  const auto px = [&](glm::dvec3 p) { return glm::dvec2(camera.project(p)); };
  const auto key = [](ScriptBuilder& s, const std::string& k, nlohmann::json mods) {
    s.key(k, "press", mods);
    s.key(k, "release", mods);
    ++s.frame;
  };

  ScriptBuilder s;
  s.key("TAB");  // panels off: the small window is all mesh
  s.key("R");
  ++s.frame;
  // Region: the right part of the tube; handle: the visible vertices of its right end.
  const glm::dvec2 a = px({0.2, 0.5, 0}), b = px({1.3, -0.5, 0});
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) s.click(p);
  s.key("ENTER");
  ++s.frame;
  s.key("C");
  s.move(px({0.85, 0.4, 0}));
  s.button("press");
  ++s.frame;
  s.move(px({1.3, -0.4, 0}));
  ++s.frame;
  s.button("release");
  s.key("C", "release");
  ++s.frame;
  // The lower front vertex of the end ring: below the gizmo's arrows, which run right and up.
  Eigen::Index grab = 0;
  double best = 1e9;
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v) {
    if (tube.positions(v, 0) < 0.999) continue;
    const double d = std::hypot(tube.positions(v, 1) + 0.1768, tube.positions(v, 2) - 0.1768);
    if (d < best) best = d, grab = v;
  }
  const glm::dvec2 g =
      px({tube.positions(grab, 0), tube.positions(grab, 1), tube.positions(grab, 2)});
  const glm::dvec2 centre{w / 2.0, h / 2.0};
  s.file("save_scenario", dir / "start.json");
  ++s.frame;
  bool first = true;
  while (s.frame < kFrames - 20) {
    // Drag the handle up (one move command), then undo, redo and undo it: the undo stack
    // ends each round as it began, so what it holds does not grow.
    s.move(g);
    s.button("press");
    ++s.frame;
    for (int i = 1; i <= 4; ++i, ++s.frame) s.move(g - glm::dvec2(0, 5.0 * i));
    s.button("release");
    ++s.frame;
    if (first) {
      s.file("save_scenario", dir / "dragged.json");
      ++s.frame;
      first = false;
    }
    key(s, "Z", {"control"});
    key(s, "Z", {"control", "shift"});
    key(s, "Z", {"control"});
    // Orbit with the right button, then back to the home view (so the handle is where the
    // next round grabs it).
    s.move(centre);
    s.events.push_back(
        {{"frame", s.frame}, {"type", "mouse_button"}, {"button", "right"}, {"action", "press"}});
    ++s.frame;
    for (int i = 1; i <= 3; ++i, ++s.frame) s.move(centre + glm::dvec2(12.0 * i, 4.0 * i));
    s.events.push_back(
        {{"frame", s.frame}, {"type", "mouse_button"}, {"button", "right"}, {"action", "release"}});
    ++s.frame;
    key(s, "F", nullptr);
  }
  s.file("save_scenario", dir / "end.json");
  s.frame = kFrames;
  s.quit();
  test::writeText(dir / "script.json", s.json(w, h));

  // Built with += (GCC 12 gives a false -Wrestrict for "literal" + std::string&&).
  std::string args = "'";
  args += (dir / "tube.obj").string();
  args += "' --replay '";
  args += (dir / "script.json").string();
  args += "' --profile '";
  args += (dir / "profile.json").string();
  args += "'";
  auto r = test::runEditor(args);
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;

  // The loop did what it says: the drag moved the handle, and the last undo took it back.
  auto start = arap::loadScenario(dir / "start.json");
  auto dragged = arap::loadScenario(dir / "dragged.json");
  auto end = arap::loadScenario(dir / "end.json");
  ASSERT_TRUE(start && dragged && end);
  ASSERT_EQ(start->constraints.handles.size(), 1u);
  ASSERT_EQ(dragged->constraints.handles.size(), 1u);
  ASSERT_EQ(end->constraints.handles.size(), 1u);
  EXPECT_GT(dragged->constraints.handles[0].transform.translate.norm(), 0.01);
  EXPECT_EQ(end->constraints.handles[0].transform.translate,
            start->constraints.handles[0].transform.translate);

  const auto profile = nlohmann::json::parse(test::readText(dir / "profile.json"));
  const auto& frames = profile["frames"];
  ASSERT_EQ(frames.size(), std::size_t(kFrames));
  const double warm = frames[kWarmUp]["rss_mib"].get<double>();
  const double last = frames.back()["rss_mib"].get<double>();
  ASSERT_GT(warm, 0.0) << "no resident memory in the profile";
  EXPECT_EQ(profile["summary"]["rss_mib"]["last"].get<double>(), last);
  std::printf("resident memory: %.1f MiB at frame %d, %.1f MiB at frame %d (%+.2f %%)\n", warm,
              kWarmUp, last, kFrames - 1, 100.0 * (last - warm) / warm);
  EXPECT_LT(last, 1.05 * warm) << "resident memory grew from " << warm << " MiB to " << last
                               << " MiB";
}

}  // namespace

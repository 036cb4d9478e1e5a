// A replay of the slice on the tet bar of `arap example`, bent and converged, in a window (under
// Xvfb when there is no DISPLAY): K cuts the near half away, the View section's side and offset
// move the plane, and K again brings back the whole solid. Validation is on, so a slice mesh
// freed while a frame still drew it would fail the run.
#include <gtest/gtest.h>

#include <filesystem>

#include "arap/test_support.hpp"
#include "engine/render/png.hpp"
#include "ui/editor_support.hpp"

namespace {

using test::difference;
using test::Json;
using test::ScriptBuilder;

void tap(ScriptBuilder& s, const std::string& key) {
  s.key(key, "press");
  s.key(key, "release");
  ++s.frame;
}

/// Drags the slider `widget` from its middle to `dx` pixels from its middle.
void dragSlider(ScriptBuilder& s, const std::string& widget, double dx) {
  s.events.push_back({{"frame", s.frame}, {"type", "mouse_move"}, {"widget", widget}});
  s.button("press");
  ++s.frame;
  s.events.push_back(
      {{"frame", s.frame}, {"type", "mouse_move"}, {"widget", widget}, {"x", dx}, {"y", 0}});
  ++s.frame;
  s.button("release");
  s.frame += 2;
}

/// A still frame of the mesh alone (no panels, no cursor marks), written to `path`; then the
/// panels again.
void shot(ScriptBuilder& s, const std::filesystem::path& path) {
  tap(s, "TAB");
  s.move({-20, -20});
  s.frame += 4;  // at rest: full-quality frames
  s.file("screenshot", path);
  ++s.frame;
  tap(s, "TAB");
  s.frame += 2;
}

/// The rightmost column with a pixel that differs from `background` (by more than 24 in a
/// channel), or −1.
int rightmostColumn(const engine::render::RgbaImage& background,
                    const engine::render::RgbaImage& image) {
  int right = -1;
  for (std::uint32_t y = 0; y < image.height; ++y)
    for (std::uint32_t x = 0; x < image.width; ++x) {
      const std::size_t i = (std::size_t(y) * image.width + x) * 4;
      for (int c = 0; c < 3; ++c)
        if (std::abs(int(image.pixels[i + c]) - int(background.pixels[i + c])) > 24)
          right = std::max(right, int(x));
    }
  return right;
}

TEST(SliceReplay, KCutsTheBentBarAndTheSliderMovesThePlane) {
  test::TempDir dir;
  const auto example = test::runCli("example '" + dir.path().string() + "'");
  ASSERT_EQ(example.status, 0) << example.err;
  const int w = 640, h = 480;
  ScriptBuilder s;
  s.events.push_back({{"frame", s.frame}, {"type", "converge"}});
  ++s.frame;
  shot(s, dir / "whole.png");
  tap(s, "K");  // from the home view: across z, the near half cut away
  shot(s, dir / "facing.png");
  // The bar's cells meet at z = 0, so that cut is flat, like the face it took away.
  s.clickWidget("View");  // at this height its section starts closed
  s.frame += 4;           // the toolbox takes a few frames to make room for it
  s.clickWidget("cut away");
  s.clickWidget("cut away/+x side");  // the plane through the middle of x: the right half goes
  dragSlider(s, "slice at", -40);     // and some more
  shot(s, dir / "cut.png");
  dragSlider(s, "slice at", -2000);  // to the lowest x: every tet cut away
  shot(s, dir / "empty.png");
  tap(s, "K");
  shot(s, dir / "whole_again.png");
  s.quit();
  test::writeText(dir / "script.json", s.json(w, h));
  const auto r = test::runEditor((dir / "bar_bend.json").string() + " --replay '" +
                                 (dir / "script.json").string() + "'");
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;

  auto whole = engine::render::readPng(dir / "whole.png");
  auto facing = engine::render::readPng(dir / "facing.png");
  auto cut = engine::render::readPng(dir / "cut.png");
  auto empty = engine::render::readPng(dir / "empty.png");
  auto again = engine::render::readPng(dir / "whole_again.png");
  ASSERT_TRUE(whole && facing && cut && empty && again) << r.err;
  ASSERT_EQ(whole->width, std::uint32_t(w));
  // With every tet cut away only the background is left: the bar's pixels are those that
  // differ from it.
  const std::size_t bar = difference(*empty, *whole).pixels;
  ASSERT_GT(bar, std::size_t(w * h / 50)) << "the bar fills a good part of the view";
  // The near half cut away: the same outline, the cut's flat face a little farther.
  EXPECT_LT(difference(*whole, *facing).pixels, bar / 2);
  // Cut across x near the middle: part of the bar, its right end gone (the bar spans most of
  // the width).
  const std::size_t kept = difference(*empty, *cut).pixels;
  EXPECT_GT(kept, bar / 10);
  EXPECT_LT(kept, bar * 3 / 4);
  EXPECT_LT(rightmostColumn(*empty, *cut), rightmostColumn(*empty, *whole) - w / 8);
  // Off again: the whole bar as before.
  EXPECT_LT(difference(*whole, *again).pixels, 20u);
}

}  // namespace

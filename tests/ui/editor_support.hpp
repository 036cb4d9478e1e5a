#pragma once
// Running `arap edit --replay` from a test, building its scripts, and comparing its pictures.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "arap/test_support.hpp"
#include "engine/render/png.hpp"

namespace test {

using Json = nlohmann::json;

/// Runs `arap edit ARGS`, under a virtual X server when there is no display.
inline CliResult runEditor(const std::string& args) {
  const char* display = std::getenv("DISPLAY");
  // Validation on: a validation message makes the editor exit with an error.
  if (display && *display) return runCli("edit --validation " + args);
  // A fresh Xvfb page-faults a new image every frame unless malloc keeps its memory.
  ::setenv("MALLOC_MMAP_THRESHOLD_", "16777216", 1);
  ::setenv("MALLOC_TRIM_THRESHOLD_", "268435456", 1);
  TempDir dir;
  const std::string cmd = "xvfb-run -a -s '-screen 0 1280x800x24' '" + std::string(ARAP_CLI) +
                          "' edit --validation " + args + " >'" + (dir / "out").string() + "' 2>'" +
                          (dir / "err").string() + "' </dev/null";
  const int raw = std::system(cmd.c_str());
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = readText(dir / "out");
  r.err = readText(dir / "err");
  return r;
}

/// Pixels whose colour differs by more than 24 in some channel, in the rows above `rows`
/// (all when 0), and the sum of their luminance change (b − a).
struct Difference {
  std::size_t pixels = 0;
  double luminance = 0;
};

inline Difference difference(const engine::render::RgbaImage& a, const engine::render::RgbaImage& b,
                             std::uint32_t rows = 0) {
  Difference d;
  const std::uint32_t height = rows ? std::min(rows, a.height) : a.height;
  for (std::size_t i = 0; i < std::size_t(a.width) * height * 4; i += 4) {
    int worst = 0;
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(int(a.pixels[i + c]) - int(b.pixels[i + c])));
    if (worst <= 24) continue;
    ++d.pixels;
    for (int c = 0; c < 3; ++c) d.luminance += double(b.pixels[i + c]) - double(a.pixels[i + c]);
  }
  return d;
}

struct ScriptBuilder {
  Json events = Json::array();
  int frame = 1;

  void key(const std::string& k, const std::string& action = "press", Json mods = nullptr) {
    Json e = {{"frame", frame}, {"type", "key"}, {"key", k}, {"action", action}};
    if (!mods.is_null()) e["mods"] = mods;
    events.push_back(e);
  }
  void move(glm::dvec2 p) {
    events.push_back({{"frame", frame}, {"type", "mouse_move"}, {"x", p.x}, {"y", p.y}});
  }
  void button(const std::string& action) {
    events.push_back(
        {{"frame", frame}, {"type", "mouse_button"}, {"button", "left"}, {"action", action}});
  }
  void file(const std::string& type, const std::filesystem::path& path) {
    events.push_back({{"frame", frame}, {"type", type}, {"path", path.string()}});
  }
  void click(glm::dvec2 p) {
    move(p);
    button("press");
    button("release");
    ++frame;
  }
  /// Moves onto a panel widget (where it was drawn last frame) and clicks it; the next
  /// events come four frames later, once the panels have seen the click (ImGui takes the
  /// release a frame after the press, and a popup it opens is measured for a frame before it
  /// shows).
  void clickWidget(const std::string& widget) {
    events.push_back({{"frame", frame}, {"type", "mouse_move"}, {"widget", widget}});
    button("press");
    button("release");
    frame += 4;
  }
  /// Replaces the text of a field: click, Ctrl+A, type, ENTER.
  void typeInto(const std::string& widget, const std::string& text) {
    clickWidget(widget);
    key("A", "press", {"control"});
    key("A", "release", {"control"});
    events.push_back({{"frame", frame}, {"type", "text"}, {"text", text}});
    ++frame;
    key("ENTER");
    key("ENTER", "release");
    frame += 2;
  }
  void scroll(double dy) {
    events.push_back({{"frame", frame}, {"type", "scroll"}, {"dx", 0}, {"dy", dy}});
  }
  void quit() { events.push_back({{"frame", frame}, {"type", "quit"}}); }
  std::string json(int w, int h) const {
    return Json{{"window", {w, h}}, {"events", events}}.dump();
  }
};

}  // namespace test

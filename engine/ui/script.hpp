#pragma once
// Input events as plain data, and replay scripts: the JSON files `arap edit --replay` plays and
// `--record` writes. Keys and buttons carry the codes of keys.hpp (GLFW's); names in files are
// GLFW's without the prefix ("R", "ENTER", "LEFT_SHIFT", "F1"), mods a list of "shift",
// "control", "alt". A mouse_move may name a panel widget ("widget": "Save mesh") or a part of
// the gizmo ("gizmo/ring/z", "gizmo/arrow/x", "gizmo/centre"): the replay moves the mouse to
// the middle of where it was drawn last frame, plus x and y when given.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "arap/result.hpp"

namespace engine::ui {

enum class EventType {
  Key,
  MouseMove,
  MouseButton,
  Scroll,
  Screenshot,    // path: PNG of the frame's output
  SaveMesh,      // path: the deformed mesh (.obj / .ply)
  SaveScenario,  // path: the editing state as a scenario
  Converge,      // iterations, tolerance: run the solver before the frame
  Text,          // text: characters typed (into the focused field)
  Drop,          // path: a file dropped onto the window
  Quit,
};

struct InputEvent {
  int frame = 0;
  EventType type = EventType::Key;
  int key = 0;     // GLFW_KEY_*
  int button = 0;  // GLFW_MOUSE_BUTTON_*
  int action = 0;  // GLFW_PRESS, GLFW_RELEASE, GLFW_REPEAT
  int mods = 0;    // GLFW_MOD_* bits
  double x = 0;    // mouse_move: pixels from the top-left corner; scroll: horizontal offset
  double y = 0;    // mouse_move: pixels; scroll: vertical offset (positive: away from the user)
  std::string path;
  std::string widget;  // mouse_move: to this widget, offset by x and y (filled in on replay)
  std::string text;    // text
  int iterations = 0;
  double tolerance = 0;
};

struct Script {
  std::uint32_t width = 1280;
  std::uint32_t height = 800;
  bool hasWindowSize = false;
  std::vector<InputEvent> events;  // sorted by frame (stable)
};

/// Parses a script; `source` names it in messages ("FILE: events[3]: unknown key \"Q!\"").
arap::Result<Script> parseScript(std::string_view json, const std::string& source);
arap::Result<Script> loadScript(const std::filesystem::path& path);
std::string toJson(const Script& script);

/// GLFW key code of a name ("R", "ENTER"), or nullopt.
std::optional<int> keyFromName(std::string_view name);
/// Name of a GLFW key code; empty for keys without one here.
std::string keyName(int key);

}  // namespace engine::ui

// Input of the editor. A person's input arrives through the GLFW callbacks, a replay's from
// the script; both become InputEvents and take one path, onEvent: recorded for --record, fed
// to Dear ImGui's IO (imgui_input.hpp), and handed to the tools unless a panel takes them.
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "engine/ui/editor_app.hpp"
#include "engine/ui/keys.hpp"

namespace engine::ui {

// The tools and scripts use keys.hpp's codes; GLFW events pass through unchanged.
static_assert(kKeyA == GLFW_KEY_A && kKeyZ == GLFW_KEY_Z && kKey0 == GLFW_KEY_0);
static_assert(kKeyEscape == GLFW_KEY_ESCAPE && kKeyEnter == GLFW_KEY_ENTER &&
              kKeyTab == GLFW_KEY_TAB && kKeyBackspace == GLFW_KEY_BACKSPACE);
static_assert(kKeyRight == GLFW_KEY_RIGHT && kKeyUp == GLFW_KEY_UP && kKeyEnd == GLFW_KEY_END);
static_assert(kKeyF1 == GLFW_KEY_F1 && kKeyF12 == GLFW_KEY_F12 && kKeySlash == GLFW_KEY_SLASH);
static_assert(kKeyLeftBracket == GLFW_KEY_LEFT_BRACKET && kKeyBackslash == GLFW_KEY_BACKSLASH &&
              kKeyRightBracket == GLFW_KEY_RIGHT_BRACKET);
static_assert(kKeyLeftShift == GLFW_KEY_LEFT_SHIFT && kKeyRightSuper == GLFW_KEY_RIGHT_SUPER &&
              kKeyKeypadEnter == GLFW_KEY_KP_ENTER && kKeyLast == GLFW_KEY_LAST);
static_assert(kMouseLeft == GLFW_MOUSE_BUTTON_LEFT && kMouseRight == GLFW_MOUSE_BUTTON_RIGHT &&
              kMouseMiddle == GLFW_MOUSE_BUTTON_MIDDLE);
static_assert(kPress == GLFW_PRESS && kRelease == GLFW_RELEASE && kRepeat == GLFW_REPEAT);
static_assert(kModShift == GLFW_MOD_SHIFT && kModControl == GLFW_MOD_CONTROL &&
              kModAlt == GLFW_MOD_ALT && kModSuper == GLFW_MOD_SUPER);

namespace {

EditorApp& appOf(GLFWwindow* window) {
  return *static_cast<EditorApp*>(glfwGetWindowUserPointer(window));
}

/// UTF-8 of one code point.
std::string utf8(unsigned int c) {
  std::string s;
  if (c < 0x80) {
    s += char(c);
  } else if (c < 0x800) {
    s += char(0xC0 | (c >> 6));
    s += char(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    s += char(0xE0 | (c >> 12));
    s += char(0x80 | ((c >> 6) & 0x3F));
    s += char(0x80 | (c & 0x3F));
  } else {
    s += char(0xF0 | (c >> 18));
    s += char(0x80 | ((c >> 12) & 0x3F));
    s += char(0x80 | ((c >> 6) & 0x3F));
    s += char(0x80 | (c & 0x3F));
  }
  return s;
}

/// The code points of UTF-8 text (bytes that do not decode are skipped).
std::vector<unsigned int> codepoints(const std::string& text) {
  std::vector<unsigned int> out;
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    const int extra = b < 0x80         ? 0
                      : (b >> 5) == 6  ? 1
                      : (b >> 4) == 14 ? 2
                      : (b >> 3) == 30 ? 3
                                       : -1;
    if (extra < 0 || i + std::size_t(extra) >= text.size()) {
      ++i;
      continue;
    }
    unsigned int c = extra == 0 ? b : b & (0x3F >> extra);
    for (int k = 1; k <= extra; ++k)
      c = (c << 6) | (static_cast<unsigned char>(text[i + k]) & 0x3F);
    out.push_back(c);
    i += std::size_t(extra) + 1;
  }
  return out;
}

}  // namespace

bool EditorApp::wantsMouse(double x, double y) const {
  if (!imgui_.created) return false;
  if (modalOpen_) return true;
  for (const auto& r : panelRects_)
    if (r.contains(x, y)) return true;
  return false;
}

void EditorApp::record(InputEvent event) {
  if (options_.record.empty()) return;
  event.frame = frame_;
  recorded_.events.push_back(std::move(event));
}

void EditorApp::onEvent(const InputEvent& e) {
  record(e);
  ImGuiIO& io = ImGui::GetIO();
  switch (e.type) {
    case EventType::MouseMove:
      imguiInput_.mouseMove(e.x, e.y);
      tools_.onCursor(e.x, e.y);
      return;
    case EventType::MouseButton: {
      imguiInput_.mouseButton(e.button, e.action != kRelease);
      const glm::dvec2 c = tools_.cursor();
      // A press over a panel is the panel's; its release still reaches the tools, which
      // ignore a release they did not see pressed.
      if (e.action == kPress && wantsMouse(c.x, c.y)) return;
      tools_.onMouseButton(e.button, e.action, e.mods);
      return;
    }
    case EventType::Scroll: {
      imguiInput_.scroll(e.x, e.y);
      const glm::dvec2 c = tools_.cursor();
      if (wantsMouse(c.x, c.y)) return;
      tools_.onScroll(e.x, e.y);
      return;
    }
    case EventType::Text:
      for (unsigned int c : codepoints(e.text)) {
        imguiInput_.character(c);
        if (c == '?' && !io.WantTextInput) panels_.help = !panels_.help;
      }
      return;
    case EventType::Drop:
      if (auto r = openFile(e.path); !r) setStatus(r.error().message, true);
      return;
    case EventType::Key:
      break;
    default:
      return;
  }
  imguiInput_.key(e.key, e.action != kRelease, e.mods);
  if (io.WantTextInput) return;  // typing into a field
  const bool press = e.action == kPress;
  const bool control = (e.mods & kModControl) != 0 || io.KeyCtrl;
  const bool shift = (e.mods & kModShift) != 0 || io.KeyShift;
  if (press && e.key == kKeyF1) {
    panels_.help = !panels_.help;
    return;
  }
  if (press && e.key == kKeyM && !control) {
    panels_.distortion = !panels_.distortion;
    return;
  }
  if (press && e.key == kKeyK && !control) {
    toggleSlice();
    return;
  }
  if (press && e.key == kKeyL && !control) {
    settings_.showWire = !settings_.showWire;
    return;
  }
  if (press && e.key == kKeyF12) {
    requestScreenshot();
    return;
  }
  if (press && e.key == kKeyTab) {
    panels_.visible = !panels_.visible;
    return;
  }
  if (press && control && e.key == kKeyS) {
    if (shift)
      browser_.open(FileBrowser::Mode::SaveAs,
                    std::filesystem::absolute(panels_.scenarioPath).parent_path(),
                    std::filesystem::path(panels_.scenarioPath).filename().string());
    else
      saveCurrent();
    return;
  }
  if (press && control && e.key == kKeyO) {
    browser_.open(FileBrowser::Mode::Open, session_.meshPath().has_parent_path()
                                               ? session_.meshPath().parent_path()
                                               : std::filesystem::path());
    return;
  }
  tools_.onKey(e.key, e.action, e.mods);
}

void EditorApp::keyCallback(GLFWwindow* window, int key, int /*scancode*/, int action, int mods) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::Key;
  e.key = key;
  e.action = action;
  e.mods = mods;
  app.onEvent(e);
}

void EditorApp::mouseButtonCallback(GLFWwindow* window, int button, int action, int mods) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::MouseButton;
  e.button = button;
  e.action = action;
  e.mods = mods;
  app.onEvent(e);
}

void EditorApp::cursorCallback(GLFWwindow* window, double x, double y) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::MouseMove;
  e.x = x;
  e.y = y;
  app.onEvent(e);
}

void EditorApp::scrollCallback(GLFWwindow* window, double dx, double dy) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::Scroll;
  e.x = dx;
  e.y = dy;
  app.onEvent(e);
}

void EditorApp::charCallback(GLFWwindow* window, unsigned int codepoint) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::Text;
  e.text = utf8(codepoint);
  app.onEvent(e);
}

void EditorApp::dropCallback(GLFWwindow* window, int count, const char** paths) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  // Several files at once: the first the editor can read.
  for (int i = 0; i < count; ++i) {
    if (!FileBrowser::readable(paths[i])) continue;
    InputEvent e;
    e.type = EventType::Drop;
    e.path = paths[i];
    app.onEvent(e);
    return;
  }
  app.setStatus("dropped files: none is a mesh or a scenario", true);
}

}  // namespace engine::ui

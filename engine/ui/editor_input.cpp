// Input of the editor: GLFW callbacks (a person's input, and replayed events, which call them
// directly), routed to ImGui and to the tools, and recorded for --record.
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <imgui.h>

#include "engine/ui/editor_app.hpp"

namespace engine::ui {

namespace {

EditorApp& appOf(GLFWwindow* window) {
  return *static_cast<EditorApp*>(glfwGetWindowUserPointer(window));
}

}  // namespace

bool EditorApp::wantsMouse(double x, double y) const {
  if (!panels_.visible || !imgui_.context) return false;
  const double w = camera_.width;
  // The panels' fixed rectangles (see drawPanels): the left and right columns. The tutorial
  // strip lets clicks through.
  (void)y;
  return x < 232 || x > w - 232;
}

void EditorApp::record(InputEvent event) {
  if (options_.record.empty()) return;
  event.frame = frame_;
  recorded_.events.push_back(std::move(event));
}

void EditorApp::keyCallback(GLFWwindow* window, int key, int scancode, int action, int mods) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::Key;
  e.key = key;
  e.action = action;
  e.mods = mods;
  app.record(std::move(e));
  ImGui_ImplGlfw_KeyCallback(window, key, scancode, action, mods);
  if (ImGui::GetIO().WantTextInput) return;
  if (key == GLFW_KEY_TAB && action == GLFW_PRESS) {
    app.panels_.visible = !app.panels_.visible;
    return;
  }
  app.tools_.onKey(key, action, mods);
}

void EditorApp::mouseButtonCallback(GLFWwindow* window, int button, int action, int mods) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::MouseButton;
  e.button = button;
  e.action = action;
  e.mods = mods;
  app.record(std::move(e));
  ImGui_ImplGlfw_MouseButtonCallback(window, button, action, mods);
  const glm::dvec2 c = app.tools_.cursor();
  if (action == GLFW_PRESS && app.wantsMouse(c.x, c.y)) return;
  app.tools_.onMouseButton(button, action, mods);
}

void EditorApp::cursorCallback(GLFWwindow* window, double x, double y) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::MouseMove;
  e.x = x;
  e.y = y;
  app.record(std::move(e));
  app.tools_.onCursor(x, y);
}

void EditorApp::scrollCallback(GLFWwindow* window, double dx, double dy) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  InputEvent e;
  e.type = EventType::Scroll;
  e.x = dx;
  e.y = dy;
  app.record(std::move(e));
  ImGui_ImplGlfw_ScrollCallback(window, dx, dy);
  const glm::dvec2 c = app.tools_.cursor();
  if (app.wantsMouse(c.x, c.y)) return;
  app.tools_.onScroll(dx, dy);
}

void EditorApp::charCallback(GLFWwindow* window, unsigned int codepoint) {
  EditorApp& app = appOf(window);
  if (app.script_ && !app.dispatching_) return;
  ImGui_ImplGlfw_CharCallback(window, codepoint);
}

}  // namespace engine::ui

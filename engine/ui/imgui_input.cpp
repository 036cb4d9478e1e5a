#include "engine/ui/imgui_input.hpp"

#include <array>
#include <utility>

#include <imgui.h>

#include "engine/ui/keys.hpp"

namespace engine::ui {

void ImGuiInput::configure(ImGuiIO& io) {
  const std::array<std::pair<ImGuiKey, int>, 22> map = {{
      {ImGuiKey_Tab, kKeyTab},
      {ImGuiKey_LeftArrow, kKeyLeft},
      {ImGuiKey_RightArrow, kKeyRight},
      {ImGuiKey_UpArrow, kKeyUp},
      {ImGuiKey_DownArrow, kKeyDown},
      {ImGuiKey_PageUp, kKeyPageUp},
      {ImGuiKey_PageDown, kKeyPageDown},
      {ImGuiKey_Home, kKeyHome},
      {ImGuiKey_End, kKeyEnd},
      {ImGuiKey_Insert, kKeyInsert},
      {ImGuiKey_Delete, kKeyDelete},
      {ImGuiKey_Backspace, kKeyBackspace},
      {ImGuiKey_Space, kKeySpace},
      {ImGuiKey_Enter, kKeyEnter},
      {ImGuiKey_Escape, kKeyEscape},
      {ImGuiKey_KeyPadEnter, kKeyKeypadEnter},
      {ImGuiKey_A, kKeyA},
      {ImGuiKey_C, kKeyC},
      {ImGuiKey_V, kKeyV},
      {ImGuiKey_X, kKeyX},
      {ImGuiKey_Y, kKeyY},
      {ImGuiKey_Z, kKeyZ},
  }};
  for (const auto& [imguiKey, key] : map) io.KeyMap[imguiKey] = key;
  io.MousePos = {-1.0f, -1.0f};  // no mouse until the first move
}

void ImGuiInput::mouseMove(double x, double y) {
  queue_.push_back({Kind::Move, x, y, 0, false, 0});
}

void ImGuiInput::mouseButton(int button, bool down) {
  if (button < 0 || button >= 5) return;
  queue_.push_back({Kind::Button, 0, 0, button, down, 0});
}

void ImGuiInput::scroll(double dx, double dy) {
  queue_.push_back({Kind::Scroll, dx, dy, 0, false, 0});
}

void ImGuiInput::key(int code, bool down, int mods) {
  if (code < 0 || code >= 512) return;
  queue_.push_back({Kind::Key, 0, 0, code, down, mods});
}

void ImGuiInput::character(unsigned int codepoint) {
  queue_.push_back({Kind::Char, 0, 0, int(codepoint), false, 0});
}

void ImGuiInput::apply(ImGuiIO& io) {
  bool buttons[5] = {};  // changed this frame
  bool anyButton = false;
  std::array<bool, 512> keys{};
  // Modifiers from the keys held; a scripted key's own mods add to them for this frame only.
  const auto held = [&](int left, int right) { return io.KeysDown[left] || io.KeysDown[right]; };
  io.KeyCtrl = held(kKeyLeftControl, kKeyRightControl);
  io.KeyShift = held(kKeyLeftShift, kKeyRightShift);
  io.KeyAlt = held(kKeyLeftAlt, kKeyRightAlt);
  while (!queue_.empty()) {
    const Event& e = queue_.front();
    switch (e.kind) {
      case Kind::Move:
        if (anyButton) return;  // the press happened where the mouse was
        io.MousePos = {float(e.x), float(e.y)};
        break;
      case Kind::Button:
        if (buttons[e.code]) return;
        buttons[e.code] = anyButton = true;
        io.MouseDown[e.code] = e.down;
        break;
      case Kind::Scroll:
        io.MouseWheelH += float(e.x);
        io.MouseWheel += float(e.y);
        break;
      case Kind::Key: {
        const auto k = std::size_t(e.code);
        if (keys[k]) return;
        keys[k] = true;
        io.KeysDown[k] = e.down;
        io.KeyCtrl = (e.mods & kModControl) || held(kKeyLeftControl, kKeyRightControl);
        io.KeyShift = (e.mods & kModShift) || held(kKeyLeftShift, kKeyRightShift);
        io.KeyAlt = (e.mods & kModAlt) || held(kKeyLeftAlt, kKeyRightAlt);
        break;
      }
      case Kind::Char:
        io.AddInputCharacter(static_cast<unsigned int>(e.code));
        break;
    }
    queue_.pop_front();
  }
}

}  // namespace engine::ui

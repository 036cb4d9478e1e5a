#pragma once
// Input for Dear ImGui from the editor's own events (a person's, through the GLFW callbacks,
// and a replay's alike) instead of the GLFW backend polling the OS cursor and keys.
//
// ImGui 1.86 reads states (io.MousePos, io.MouseDown, io.KeysDown) once per frame, not
// events: a press and its release in one frame would never be seen. So events queue here and
// apply() hands them over at the start of each frame, stopping before an event that would
// undo a change made this frame (a button's release after its press, a move after a press);
// the rest follow in the next frames.
#include <deque>

struct ImGuiIO;

namespace engine::ui {

class ImGuiInput {
 public:
  /// io.KeyMap for the editor's key codes (keys.hpp), and the initial state.
  static void configure(ImGuiIO& io);

  void mouseMove(double x, double y);
  void mouseButton(int button, bool down);
  void scroll(double dx, double dy);
  void key(int key, bool down, int mods);
  void character(unsigned int codepoint);

  /// Before ImGui::NewFrame.
  void apply(ImGuiIO& io);
  bool pending() const { return !queue_.empty(); }

 private:
  enum class Kind { Move, Button, Scroll, Key, Char };
  struct Event {
    Kind kind = Kind::Move;
    double x = 0, y = 0;
    int code = 0;  // button, key or codepoint
    bool down = false;
    int mods = 0;
  };
  std::deque<Event> queue_;
};

}  // namespace engine::ui

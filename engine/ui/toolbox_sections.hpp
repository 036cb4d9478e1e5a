#pragma once
// Which of the toolbox's sections are open, so that the column fits the window: every tool
// stays reachable by clicks at any height, with no scrolling (a replay, like a person, cannot
// click a widget scrolled out of sight). When the open sections are taller than the column may
// be, the one opened longest ago closes; the section opened last never closes for room (if it
// alone is too tall, the column scrolls). A section closed for room opens again once the column
// has room for it; one the user closed stays closed. No ImGui here: the panels report heights.
#include <array>
#include <cstdint>

namespace engine::ui {

/// The toolbox's sections, top to bottom.
enum class Section : int { Solver, Handles, Tools, View, Files };
inline constexpr int kSectionCount = 5;

class ToolboxSections {
 public:
  bool open(Section s) const { return state(s).open; }
  /// The user opened or closed `s` (its header was clicked).
  void setOpen(Section s, bool open);
  /// After a frame drawn with the current sections: `height` is what the column's content
  /// took, `available` what the window gives it, `bodies[i]` the height of section i's body
  /// (0 where it was closed: its last known height is kept). Closes sections until the
  /// content fits, or opens one closed for room when it fits again; true when it changed
  /// something (the next frame is laid out anew).
  bool fit(float height, float available, const std::array<float, kSectionCount>& bodies);

 private:
  struct State {
    bool open = true;
    bool closedForRoom = false;
    std::uint64_t openedAt = 0;  // when it was last opened (a counter, not a clock)
    float body = 0;              // height of its body when last drawn open
  };
  State& state(Section s) { return states_[std::size_t(s)]; }
  const State& state(Section s) const { return states_[std::size_t(s)]; }

  std::array<State, kSectionCount> states_{};
  std::uint64_t clock_ = 0;
};

}  // namespace engine::ui

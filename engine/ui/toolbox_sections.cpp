#include "engine/ui/toolbox_sections.hpp"

namespace engine::ui {

void ToolboxSections::setOpen(Section s, bool open) {
  State& st = state(s);
  if (st.open == open) return;
  st.open = open;
  st.closedForRoom = false;  // the user's choice from now on
  if (open) st.openedAt = ++clock_;
}

bool ToolboxSections::fit(float height, float available,
                          const std::array<float, kSectionCount>& bodies) {
  for (int i = 0; i < kSectionCount; ++i)
    if (states_[std::size_t(i)].open) states_[std::size_t(i)].body = bodies[std::size_t(i)];
  if (height > available) {
    // The sections opened longest ago go until the rest fits (their bodies were measured
    // this frame, so one frame settles it); among those never opened by hand (all at 0 when
    // the editor starts) the lowest first, so that the solver and the tools stay longest.
    int newest = -1;
    for (int i = 0; i < kSectionCount; ++i) {
      const State& st = states_[std::size_t(i)];
      if (st.open && st.openedAt > 0 &&
          (newest < 0 || st.openedAt > states_[std::size_t(newest)].openedAt))
        newest = i;
    }
    bool changed = false;
    while (height > available) {
      int victim = -1;
      for (int i = kSectionCount - 1; i >= 0; --i) {
        const State& st = states_[std::size_t(i)];
        if (!st.open || i == newest) continue;
        if (victim < 0 || st.openedAt < states_[std::size_t(victim)].openedAt) victim = i;
      }
      if (victim < 0) break;  // one section alone is too tall: the column scrolls
      State& st = states_[std::size_t(victim)];
      st.open = false;
      st.closedForRoom = true;
      height -= st.body;
      changed = true;
    }
    return changed;
  }
  // Room again (a taller window, a section closed): the highest section closed for room that
  // fits opens, keeping its place in the order of closing.
  for (State& st : states_)
    if (st.closedForRoom && height + st.body <= available) {
      st.open = true;
      st.closedForRoom = false;
      return true;
    }
  return false;
}

}  // namespace engine::ui

#pragma once
// Where the panels drew their widgets last frame, by label, so that a replay can move the
// mouse onto "Save mesh" or "weights/uniform" instead of hard-coding pixels.
#include <map>
#include <optional>
#include <string>

#include <imgui.h>

namespace engine::ui {

class WidgetNotes {
 public:
  /// Notes the last ImGui item under `label`, when it is on screen (not scrolled or clipped
  /// away: a replay cannot click what a person could not see).
  void note(const std::string& label) {
    if (!ImGui::IsItemVisible()) return;
    rects_[label] = {ImGui::GetItemRectMin(), ImGui::GetItemRectMax()};
  }
  /// Notes a rectangle drawn by hand (the gizmo's parts).
  void noteRect(const std::string& label, ImVec2 min, ImVec2 max) { rects_[label] = {min, max}; }
  /// The middle of the widget, or nullopt when it was not drawn last frame.
  std::optional<ImVec2> centre(const std::string& label) const {
    auto it = rects_.find(label);
    if (it == rects_.end()) return std::nullopt;
    return ImVec2{0.5f * (it->second.min.x + it->second.max.x),
                  0.5f * (it->second.min.y + it->second.max.y)};
  }
  void clear() { rects_.clear(); }

 private:
  struct Rect {
    ImVec2 min, max;
  };
  std::map<std::string, Rect> rects_;
};

/// A combo whose items are noted as "LABEL/ITEM" (and the box as "LABEL") for replays.
inline bool comboNoted(WidgetNotes& notes, const char* label, int& index, const char* const* items,
                       int count) {
  bool changed = false;
  const char* preview = index >= 0 && index < count ? items[index] : "";
  const bool open = ImGui::BeginCombo(label, preview);
  notes.note(label);
  if (!open) return false;
  for (int i = 0; i < count; ++i) {
    if (ImGui::Selectable(items[i], i == index)) {
      changed = i != index;
      index = i;
    }
    notes.note(std::string(label) + "/" + items[i]);
  }
  ImGui::EndCombo();
  return changed;
}

}  // namespace engine::ui

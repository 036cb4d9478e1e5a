#pragma once
// A small file browser drawn with Dear ImGui (Debian packages no file-dialog library): a
// folder's subfolders and the files with the editor's extensions, a name field, and OK /
// Cancel. Widgets are noted as "browser/name", "browser/ok", "browser/cancel", "browser/up"
// and "browser/entry/NAME" for replays.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/ui/widget_notes.hpp"

namespace engine::ui {

class FileBrowser {
 public:
  enum class Mode { Open, SaveAs };

  void open(Mode mode, const std::filesystem::path& folder, const std::string& name = {});
  void close() { visible_ = false; }
  bool visible() const { return visible_; }
  Mode mode() const { return mode_; }
  /// Draws the browser centred in a `width` × `height` window; the chosen path (absolute) on
  /// the frame it is chosen, else nullopt.
  std::optional<std::filesystem::path> draw(WidgetNotes& notes, float width, float height);

  /// Extensions the editor reads (meshes and scenarios), lower case with the dot.
  static bool readable(const std::filesystem::path& path);

 private:
  void list();

  bool visible_ = false;
  Mode mode_ = Mode::Open;
  std::filesystem::path folder_;
  std::vector<std::string> folders_;  // names, sorted
  std::vector<std::string> files_;
  char name_[256] = "";
  std::string error_;
};

}  // namespace engine::ui

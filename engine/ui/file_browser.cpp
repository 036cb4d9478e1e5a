#include "engine/ui/file_browser.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <system_error>

namespace engine::ui {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

bool FileBrowser::readable(const fs::path& path) {
  const std::string ext = lower(path.extension().string());
  return ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl" || ext == ".json";
}

void FileBrowser::open(Mode mode, const fs::path& folder, const std::string& name) {
  mode_ = mode;
  std::error_code ec;
  folder_ = fs::absolute(folder.empty() ? fs::current_path(ec) : folder, ec);
  std::snprintf(name_, sizeof name_, "%s", name.c_str());
  error_.clear();
  visible_ = true;
  list();
}

void FileBrowser::list() {
  folders_.clear();
  files_.clear();
  std::error_code ec;
  for (fs::directory_iterator it(folder_, fs::directory_options::skip_permission_denied, ec), end;
       !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::error_code typeError;
    if (it->is_directory(typeError))
      folders_.push_back(name);
    else if (readable(it->path()))
      files_.push_back(name);
  }
  if (ec) error_ = folder_.string() + ": " + ec.message();
  std::sort(folders_.begin(), folders_.end());
  std::sort(files_.begin(), files_.end());
}

std::optional<fs::path> FileBrowser::draw(WidgetNotes& notes, float width, float height) {
  if (!visible_) return std::nullopt;
  const float w = std::min(520.0f, width - 20.0f);
  const float h = std::min(420.0f, height - 20.0f);
  ImGui::SetNextWindowPos({0.5f * (width - w), 0.5f * (height - h)}, ImGuiCond_Always);
  ImGui::SetNextWindowSize({w, h}, ImGuiCond_Always);
  const char* title = mode_ == Mode::Open ? "Open a mesh or scenario" : "Save as";
  bool open = true;
  ImGui::Begin(title, &open,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  std::optional<fs::path> chosen;
  if (ImGui::Button("Up")) {
    folder_ = folder_.parent_path();
    list();
  }
  notes.note("browser/up");
  ImGui::SameLine();
  ImGui::TextWrapped("%s", folder_.string().c_str());
  const float footer = ImGui::GetFrameHeightWithSpacing() * 2 + ImGui::GetTextLineHeight();
  ImGui::BeginChild("entries", {0, -footer}, true);
  std::string enter;
  for (const auto& f : folders_) {
    const std::string label = f + "/";
    if (ImGui::Selectable(label.c_str(), false, ImGuiSelectableFlags_AllowDoubleClick) &&
        ImGui::IsMouseDoubleClicked(0))
      enter = f;
    notes.note("browser/entry/" + label);
  }
  for (const auto& f : files_) {
    const bool selected = f == name_;
    if (ImGui::Selectable(f.c_str(), selected, ImGuiSelectableFlags_AllowDoubleClick)) {
      std::snprintf(name_, sizeof name_, "%s", f.c_str());
      if (ImGui::IsMouseDoubleClicked(0)) chosen = folder_ / f;
    }
    notes.note("browser/entry/" + f);
  }
  ImGui::EndChild();
  if (!enter.empty()) {
    folder_ /= enter;
    list();
  }
  ImGui::SetNextItemWidth(-1);
  const bool entered =
      ImGui::InputText("##name", name_, sizeof name_, ImGuiInputTextFlags_EnterReturnsTrue);
  notes.note("browser/name");
  if (!error_.empty())
    ImGui::TextColored({1.0f, 0.5f, 0.4f, 1.0f}, "%s", error_.c_str());
  else
    ImGui::TextDisabled(mode_ == Mode::Open
                            ? "OBJ, PLY, OFF, STL or scenario (.json)"
                            : ".json: the edit as a scenario; .obj, .ply: the mesh");
  const bool ok = ImGui::Button(mode_ == Mode::Open ? "Open" : "Save");
  notes.note("browser/ok");
  ImGui::SameLine();
  if (ImGui::Button("Cancel")) open = false;
  notes.note("browser/cancel");
  if ((ok || entered) && std::strlen(name_) > 0) {
    const fs::path target = fs::path(name_).is_absolute() ? fs::path(name_) : folder_ / name_;
    std::error_code ec;
    if (fs::is_directory(target, ec)) {
      folder_ = target;
      name_[0] = 0;
      list();
    } else {
      chosen = target;
    }
  }
  ImGui::End();
  if (!open || chosen) visible_ = false;
  return chosen;
}

}  // namespace engine::ui

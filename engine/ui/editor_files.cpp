// Files in the editor: Open… and drag-and-drop, Save as…, Ctrl+S; the status line's messages
// and the font.
#include <cctype>
#include <cstdio>
#include <system_error>

#include <imgui.h>

#include "arap/mesh_io.hpp"
#include "engine/ui/editor_app.hpp"

namespace engine::ui {

namespace fs = std::filesystem;

arap::Result<void> EditorApp::openFile(const fs::path& path) {
  auto doc = readDocument(path, {});
  if (!doc) return doc.error();
  const bool scenario = doc->constraints.has_value();
  // The old mesh's GPU objects go once no frame uses them.
  detachStep();
  session_.close();
  renderMesh_ = std::make_unique<render::RenderMesh>(presenter_->renderer(), doc->mesh);
  auto opened = session_.open(std::move(doc.value()), panels_.backend == 1 ? "gpu" : "cpu");
  attachStep();
  panels_.backend = gpuStep_ ? 1 : 0;
  panels_.energy = int(session_.model().energyType);
  panels_.weights = int(session_.model().weightType);
  if (script_) session_.solver().poll(true);
  autosavedAt_ = 0;
  homeView();
  poseChanged();
  lastStep_ = {};
  energyHistory_.clear();
  vertexEnergy_.clear();
  hover_.reset();
  dragStartEnergy_ = -1;
  profile_.mesh = session_.meshPath().string();
  if (scenario) {
    // Ctrl+S saves back where it came from unless the user picks another name.
    std::snprintf(panels_.scenarioPath, sizeof panels_.scenarioPath, "%s",
                  fs::absolute(path).string().c_str());
  }
  setStatus("opened " + fs::absolute(path).string() +
            (opened ? std::string() : " (" + opened.error().message + ")"));
  return {};
}

arap::Result<void> EditorApp::saveAs(const fs::path& path) {
  const fs::path target = fs::absolute(path);
  const std::string ext = arap::lowerExtension(target);
  if (ext == ".json") {
    if (auto r = session_.saveScenario(target); !r) return r;
    std::snprintf(panels_.scenarioPath, sizeof panels_.scenarioPath, "%s", target.string().c_str());
  } else if (ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl") {
    if (auto r = session_.saveMesh(target); !r) return r;
    std::snprintf(panels_.meshPath, sizeof panels_.meshPath, "%s", target.string().c_str());
  } else {
    return arap::makeError(target.string() +
                           ": save as .json (the edit as a scenario) or .obj / .ply (the mesh)");
  }
  setStatus("saved " + target.string());
  return {};
}

void EditorApp::saveCurrent() {
  const fs::path path = fs::absolute(panels_.scenarioPath);
  auto r = session_.saveScenario(path);
  setStatus(r ? "saved " + path.string() : r.error().message, !r);
}

void EditorApp::setStatus(std::string text, bool error) {
  if (error || script_) std::fprintf(stderr, "edit: %s\n", text.c_str());
  status_ = {std::move(text), error};
}

void EditorApp::loadFont() {
  // DejaVu Sans (fonts-dejavu-core) has every glyph the panels print ("…", "°", "×", "≥");
  // without it ImGui's built-in font is used, and the panels print "..." instead.
  static const ImWchar kRanges[] = {
      0x0020, 0x00FF,  // Latin-1: °, ×, ±
      0x2013, 0x2014,  // dashes
      0x2026, 0x2026,  // …
      0x2190, 0x2193,  // arrows
      0x2212, 0x2212,  // minus
      0x2264, 0x2265,  // ≤ ≥
      0,
  };
  ImGuiIO& io = ImGui::GetIO();
  const char* kFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  std::error_code ec;
  if (fs::exists(kFont, ec) && io.Fonts->AddFontFromFileTTF(kFont, 13.0f, nullptr, kRanges)) {
    panels_.fullFont = true;
    return;
  }
  io.Fonts->AddFontDefault();
  panels_.fullFont = false;
}

}  // namespace engine::ui

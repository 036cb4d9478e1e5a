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
  if (auto r = openDocument(std::move(doc.value()), fs::absolute(path).string()); !r) return r;
  if (scenario) {
    // Ctrl+S saves back where it came from unless the user picks another name.
    std::snprintf(panels_.scenarioPath, sizeof panels_.scenarioPath, "%s",
                  fs::absolute(path).string().c_str());
  }
  return {};
}

arap::Result<void> EditorApp::openDocument(Document doc, const std::string& name) {
  // The old mesh's GPU objects go once no frame uses them.
  detachStep();
  session_.close();
  // The device is idle: the slice's meshes can go now.
  sliceMesh_.reset();
  retiredMeshes_.clear();
  slice_.reset(doc.mesh);
  renderMesh_ = std::make_unique<render::RenderMesh>(presenter_->renderer(), doc.mesh);
  auto opened = session_.open(std::move(doc), panels_.backend == 1 ? "gpu" : "cpu");
  attachStep();
  panels_.backend = gpuStep_ ? 1 : 0;
  panels_.energy = int(session_.model().energyType);
  panels_.weights = int(session_.model().weightType);
  if (script_) session_.solver().poll(true);
  autosaved_ = autosaveContent(session_);  // the file holds it
  homeView();
  poseChanged();
  lastStep_ = {};
  energyHistory_.clear();
  vertexEnergy_.clear();
  hover_.reset();
  dragStartEnergy_ = -1;
  profile_.mesh = session_.meshPath().string();
  setStatus("opened " + name + (opened ? std::string() : " (" + opened.error().message + ")"));
  return {};
}

arap::Result<void> EditorApp::saveAs(const fs::path& path) {
  const fs::path target = fs::absolute(path);
  const std::string ext = arap::lowerExtension(target);
  if (ext == ".json") {
    if (auto r = session_.saveScenario(target); !r) return r;
    std::snprintf(panels_.scenarioPath, sizeof panels_.scenarioPath, "%s", target.string().c_str());
  } else if (ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl" || ext == ".mesh" ||
             ext == ".msh" || ext == ".node" || ext == ".ele") {
    // The writer refuses what it cannot write (OFF, STL; TetGen files for a surface).
    if (auto r = session_.saveMesh(target); !r) return r;
    std::snprintf(panels_.meshPath, sizeof panels_.meshPath, "%s", target.string().c_str());
  } else {
    return arap::makeError(target.string() +
                           ": save as .json (the edit as a scenario), .obj / .ply (the mesh) or "
                           ".mesh / .msh / .node (a volume with its tets)");
  }
  setStatus("saved " + target.string());
  return {};
}

void EditorApp::saveCurrent() {
  const fs::path path = fs::absolute(panels_.scenarioPath);
  auto r = session_.saveScenario(path);
  setStatus(r ? "saved " + path.string() : r.error().message, !r);
}

// --- Recovery ------------------------------------------------------------------------------

arap::Result<void> EditorApp::restoreAutosave(const fs::path& path) {
  auto doc = loadAutosave(path);
  if (!doc) return doc.error();
  const arap::Constraints constraints = *doc->constraints;
  const arap::ArapModel& model = session_.model();
  const bool sameMesh = doc->mesh.positions.rows() == model.rest.positions.rows() &&
                        doc->mesh.triangles.rows() == model.rest.triangles.rows() &&
                        doc->mesh.positions == model.rest.positions &&
                        doc->mesh.triangles == model.rest.triangles;
  if (!sameMesh || doc->energy != model.energyType || doc->weights != model.weightType ||
      doc->srAlpha != session_.srAlpha()) {
    // The autosave's mesh and settings, bare; its edit follows as the step undo takes back.
    doc->constraints.reset();
    const std::string name = doc->meshPath.string();
    if (auto r = openDocument(std::move(doc.value()), name); !r) return r;
  }
  const EditState before = session_.state();
  const arap::Positions poseBefore = session_.pose();
  session_.state() = fromConstraints(constraints, session_.model().rest.vertexCount());
  commit("restore autosave", before, poseBefore);
  poseDirty_ = true;
  return {};
}

void EditorApp::drawRecoveryDialog() {
  const LeftAutosave left = *recovery_->offer();
  constexpr const char* kTitle = "Restore the last edit?";
  ImGui::OpenPopup(kTitle);
  if (!ImGui::BeginPopupModal(kTitle, nullptr, ImGuiWindowFlags_AlwaysAutoResize)) return;
  ImGui::TextUnformatted("The last session ended unexpectedly. Restore its edit?");
  ImGui::TextDisabled("%s", left.describe().c_str());
  if (!recoveryError_.empty()) {
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.0f);
    ImGui::TextColored({1.0f, 0.45f, 0.4f, 1.0f}, "%s", recoveryError_.c_str());
    ImGui::PopTextWrapPos();
  }
  if (ImGui::Button("Restore")) {
    if (auto r = restoreAutosave(left.path); !r) {
      // Kept, and the dialog stays open: the user can still discard it.
      recoveryError_ = r.error().message;
      setStatus(recoveryError_, true);
    } else {
      recoveryError_.clear();
      ImGui::CloseCurrentPopup();
      auto saved = recovery_->restored([this](const fs::path&) { return autosave(true); });
      if (saved)
        setStatus("restored the edit of " + left.describe() + " (Ctrl+Z takes it back)");
      else
        setStatus("restored the edit; " + saved.error().message, true);
    }
  }
  widgets_.note("Restore");
  ImGui::SameLine();
  if (ImGui::Button("Discard")) {
    recoveryError_.clear();
    ImGui::CloseCurrentPopup();
    auto r = recovery_->discard();
    setStatus(r ? "discarded the autosave of " + left.describe() : r.error().message, !r);
  }
  widgets_.note("Discard");
  ImGui::EndPopup();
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

// The editor's Dear ImGui panels. Fixed layout that leaves the centre of the window free:
//   toolbox   left column,  x ∈ [0, 230]
//   tutorial  top strip,    x ∈ [232, w − 232], y ∈ [0, 70], translucent, clicks pass through
//   profiler  right column, x ∈ [w − 230, w]
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include <imgui.h>

#include "engine/ui/editor_app.hpp"

namespace engine::ui {

namespace {

constexpr float kColumn = 230.0f;

// A sparsity pattern as a square of `side` pixels: dark where the matrix has non-zeros, darker
// where it has more. Cells are merged down to at most 64 × 64 rectangles per frame.
void drawSparsity(const arap::SparsityImage& image, float side) {
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImDrawList* draw = ImGui::GetWindowDrawList();
  draw->AddRectFilled(origin, {origin.x + side, origin.y + side}, IM_COL32(250, 250, 250, 255));
  if (image.size > 0) {
    const int merge = std::max(1, image.size / 64);
    const int cells = (image.size + merge - 1) / merge;
    const float cell = side / float(cells);
    std::uint32_t peak = 1;
    for (auto c : image.counts) peak = std::max(peak, c);
    for (int r = 0; r < cells; ++r)
      for (int c = 0; c < cells; ++c) {
        std::uint32_t count = 0;
        for (int rr = r * merge; rr < std::min(image.size, (r + 1) * merge); ++rr)
          for (int cc = c * merge; cc < std::min(image.size, (c + 1) * merge); ++cc)
            count += image.counts[std::size_t(rr) * std::size_t(image.size) + std::size_t(cc)];
        if (count == 0) continue;
        const float density = std::min(1.0f, float(count) / float(peak) * float(merge * merge));
        const auto shade = static_cast<int>(170.0f * (1.0f - std::sqrt(density)));
        const ImVec2 a{origin.x + c * cell, origin.y + r * cell};
        draw->AddRectFilled(a, {a.x + std::max(cell, 1.0f), a.y + std::max(cell, 1.0f)},
                            IM_COL32(shade, shade, shade + 60, 255));
      }
  }
  ImGui::Dummy({side, side});
}
constexpr float kStrip = 70.0f;
constexpr ImGuiWindowFlags kFixed =
    ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse;

void place(float x, float y, float w, float h) {
  ImGui::SetNextWindowPos({x, y}, ImGuiCond_Always);
  ImGui::SetNextWindowSize({w, h}, ImGuiCond_Always);
}

/// A column of fixed width as tall as its content (less to draw than a full-height one).
void placeColumn(float x, float maxHeight) {
  ImGui::SetNextWindowPos({x, 0}, ImGuiCond_Always);
  ImGui::SetNextWindowSizeConstraints({kColumn, 0}, {kColumn, maxHeight});
}

const char* kEnergies[] = {"spokes", "spokes_and_rims"};
const char* kWeights[] = {"cotan", "cotan_clamped", "uniform"};
const char* kBackends[] = {"cpu", "gpu"};

}  // namespace

void EditorApp::applyModelSettings() {
  const auto energy = arap::EnergyType(panels_.energy);
  const auto weights = arap::WeightType(panels_.weights);
  const std::string backend = kBackends[panels_.backend];
  const bool sameModel = energy == model_->energyType && weights == model_->weightType;
  if (sameModel && (gpuStep_ != nullptr) == (panels_.backend == 1)) return;
  const arap::Positions pose = solver_->positions();
  context_->device().waitIdle();
  solver_.reset();
  local_.reset();
  if (!sameModel) {
    arap::Mesh rest = model_->rest;
    model_ = std::make_unique<arap::ArapModel>(arap::buildModel(std::move(rest), weights, energy));
  }
  if (auto r = makeSolver(backend); !r) {
    panels_.message = r.error().message;
    panels_.backend = 0;
    (void)makeSolver("cpu");
  }
  profile_.backend = local_->name();
  solver_->setConstraints(toConstraints(state_, model_->rest.vertexCount()));
  solver_->restorePose(pose);
}

void EditorApp::drawPanels() {
  const float w = float(camera_.width);
  const float h = float(camera_.height);

  placeColumn(0, h);
  ImGui::Begin("Toolbox", nullptr, kFixed | ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::PushItemWidth(118);
  ImGui::Text("%zu vertices, %zu faces", model_->rest.vertexCount(), model_->rest.faceCount());
  ImGui::SliderInt("iter/frame", &options_.iterationsPerFrame, 0, 32);
  float tolerance = float(tolerance_);
  if (ImGui::InputFloat("tolerance", &tolerance, 0, 0, "%.1e"))
    tolerance_ = std::max(0.0, double(tolerance));
  bool changed = ImGui::Combo("backend", &panels_.backend, kBackends, 2);
  changed |= ImGui::Combo("energy", &panels_.energy, kEnergies, 2);
  changed |= ImGui::Combo("weights", &panels_.weights, kWeights, 3);
  if (changed) applyModelSettings();
  ImGui::Separator();
  if (solver_->rebuilding())
    ImGui::TextColored({1.0f, 0.8f, 0.3f, 1.0f}, "rebuilding factor…");
  else if (solver_->following())
    ImGui::Text("following (%zu free)", solver_->system() ? solver_->system()->freeCount() : 0);
  else
    ImGui::TextWrapped("idle: %s", solver_->status().c_str());
  if (const arap::System* s = solver_->system())
    ImGui::Text("%s, factor %.0f ms", s->solverName().c_str(), s->factorizeMs());
  ImGui::Text("handles: %zu (current %d)", state_.handles.size(), state_.currentHandle + 1);
  drawHandlePanel();
  ImGui::Separator();
  if (ImGui::Button("Lasso (R)")) tools_.onKey('R', 1, 0);
  ImGui::SameLine();
  if (ImGui::Button("New handle (N)")) tools_.onKey('N', 1, 0);
  if (ImGui::Button("Undo")) undo();
  ImGui::SameLine();
  if (ImGui::Button("Redo")) redo();
  ImGui::SameLine();
  if (ImGui::Button("Home (F)")) homeView();
  if (ImGui::Button("Converge")) {
    lastStep_ = solver_->step(2000, 1e-9);
    poseDirty_ = true;
  }
  ImGui::SameLine();
  if (ImGui::Button("Reset pose")) {
    solver_->resetPose();
    poseDirty_ = true;
  }
  if (ImGui::Button("Reset constraints")) resetConstraints();
  ImGui::Separator();
  ImGui::Checkbox("SSAO", &panels_.ssao);
  ImGui::SameLine();
  ImGui::Checkbox("rest wire", &settings_.showRest);
  ImGui::Checkbox("cheaper frames while moving", &panels_.lightWhileDragging);
  ImGui::Separator();
  ImGui::InputText("##mesh", panels_.meshPath, sizeof panels_.meshPath);
  if (ImGui::Button("Save mesh")) {
    auto r = saveMesh(panels_.meshPath);
    panels_.message = r ? std::string("saved ") + panels_.meshPath : r.error().message;
  }
  ImGui::InputText("##scenario", panels_.scenarioPath, sizeof panels_.scenarioPath);
  if (ImGui::Button("Save scenario")) {
    auto r = saveScenario(panels_.scenarioPath);
    panels_.message = r ? std::string("saved ") + panels_.scenarioPath : r.error().message;
  }
  if (undo_.dirty()) ImGui::TextColored({1.0f, 0.6f, 0.4f, 1.0f}, "unsaved changes");
  ImGui::TextDisabled("autosave: %s", autosavePath_.filename().string().c_str());
  if (!panels_.message.empty()) ImGui::TextWrapped("%s", panels_.message.c_str());
  ImGui::PopItemWidth();
  ImGui::End();

  place(kColumn + 2, 0, std::max(w - 2 * kColumn - 4, 50.0f), kStrip);
  // Clicks go through the tutorial strip to the mesh: the home view puts the mesh under it.
  ImGui::SetNextWindowBgAlpha(0.45f);
  ImGui::Begin("Next step", nullptr, kFixed | ImGuiWindowFlags_NoInputs);
  ImGui::TextWrapped("%s", tools_.hint(state_).c_str());
  ImGui::TextDisabled(
      "right drag orbit, middle pan, wheel zoom, WASD fly, F home, Ctrl+Z undo, TAB panels");
  ImGui::End();

  placeColumn(w - kColumn, h);
  ImGui::Begin("Profiler", nullptr, kFixed | ImGuiWindowFlags_AlwaysAutoResize);
  const double frameMs = frameHistory_.empty() ? 0.0 : double(frameHistory_.back());
  ImGui::Text("frame %.1f ms (%.0f fps)", frameMs, frameMs > 0 ? 1000.0 / frameMs : 0.0);
  ImGui::Text("%s", local_->name().c_str());
  ImGui::Text("local step %6.2f ms", lastStep_.localMs);
  ImGui::Text("solve      %6.2f ms", lastStep_.solveMs);
  const render::PassTimes& t = renderer_->lastPassTimes();
  ImGui::Text("gpu normals %5.2f ms", t.normals);
  ImGui::Text("gpu scene   %5.2f ms", t.scene);
  ImGui::Text("gpu ssao    %5.2f ms", t.ssao);
  ImGui::Text("gpu blur    %5.2f ms", t.blur);
  ImGui::Text("gpu final   %5.2f ms", t.composite);
  if (!frameHistory_.empty())
    ImGui::PlotLines("##frame", frameHistory_.data(), int(frameHistory_.size()), 0, "frame ms",
                     0.0f, FLT_MAX, {kColumn - 16, 60});
  ImGui::Text("energy %.6g", lastStep_.energy);
  if (!energyHistory_.empty())
    ImGui::PlotLines("##energy", energyHistory_.data(), int(energyHistory_.size()), 0, "energy",
                     FLT_MAX, FLT_MAX, {kColumn - 16, 80});
  ImGui::Text("undo: %zu/%zu %s", undo_.position(), undo_.size(), undo_.undoName().c_str());
  if (const arap::System* system = solver_->system()) {
    // The seed's view of the system: L_ff before factorization, and the factor L after.
    ImGui::Text("L_ff %zu nz   L %zu nz", system->matrixNonZeros(), system->factorNonZeros());
    const float side = (kColumn - 24) / 2;
    drawSparsity(system->matrixPattern(), side);
    ImGui::SameLine();
    drawSparsity(system->factorPattern(), side);
  }
  ImGui::End();
}

void EditorApp::drawHandlePanel() {
  if (state_.handles.empty()) return;
  int group = std::clamp(state_.currentHandle, 0, int(state_.handles.size()) - 1) + 1;
  if (ImGui::SliderInt("group", &group, 1, int(state_.handles.size())))
    state_.currentHandle = group - 1;
  state_.currentHandle = group - 1;
  const EditState snapshot = state_;
  arap::RigidTransform& t = state_.handles[std::size_t(group - 1)].transform;
  // Each widget edits live; letting go of it makes one undo entry.
  const auto track = [&](bool edited, const char* name) {
    if (ImGui::IsItemActivated()) {
      gizmoBefore_ = snapshot;
      gizmoPoseBefore_ = solver_->positions();
    }
    if (edited) stateChanged();
    if (ImGui::IsItemDeactivatedAfterEdit()) commit(name, gizmoBefore_, gizmoPoseBefore_);
  };
  const float speed = float(renderMesh_->restBounds().radius() * 0.004);
  float move[3] = {float(t.translate.x()), float(t.translate.y()), float(t.translate.z())};
  const bool moved = ImGui::DragFloat3("move", move, speed);
  if (moved) t.translate = Eigen::Vector3d(move[0], move[1], move[2]);
  track(moved, "move handle");
  int axis = t.axis.x() != 0 ? 0 : t.axis.y() != 0 ? 1 : 2;
  if (ImGui::Combo("axis", &axis, "x\0y\0z\0")) {
    const EditState before = state_;
    t.axis = Eigen::Vector3d::Unit(axis);
    commit("rotation axis", before, solver_->positions());
  }
  float degrees = float(t.degrees);
  const bool turned = ImGui::SliderFloat("degrees", &degrees, -180.0f, 180.0f, "%.1f");
  if (turned) t.degrees = degrees;
  track(turned, "rotate handle");
}

void EditorApp::drawQuitDialog() {
  ImGui::OpenPopup("Unsaved changes");
  if (!ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize))
    return;
  ImGui::Text("The edit has changes that are not saved as a scenario.");
  if (ImGui::Button("Save scenario and quit")) {
    auto r = saveScenario(panels_.scenarioPath);
    panels_.message = r ? std::string("saved ") + panels_.scenarioPath : r.error().message;
    quitConfirmed_ = quit_ = r.ok();
    quitDialog_ = !r.ok();
  }
  ImGui::SameLine();
  if (ImGui::Button("Quit without saving")) quitConfirmed_ = quit_ = true;
  ImGui::SameLine();
  if (ImGui::Button("Cancel")) {
    quitDialog_ = false;
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
}

void EditorApp::drawOverlay() {
  ImDrawList* draw = ImGui::GetForegroundDrawList();
  const ImU32 lassoColour = IM_COL32(80, 230, 120, 255);
  const auto& corners = tools_.lassoCorners();
  if (tools_.mode() == ToolMode::Lasso && !corners.empty()) {
    std::vector<ImVec2> points;
    for (const auto& c : corners) points.push_back({float(c.x), float(c.y)});
    const glm::dvec2 cur = tools_.cursor();
    points.push_back({float(cur.x), float(cur.y)});
    draw->AddPolyline(points.data(), int(points.size()), lassoColour, ImDrawFlags_Closed, 2.0f);
  }
  const Gizmo g = tools_.gizmo();
  if (g.visible) {
    const ImU32 colours[3] = {IM_COL32(230, 70, 70, 255), IM_COL32(80, 210, 80, 255),
                              IM_COL32(80, 130, 250, 255)};
    const ImVec2 c{float(g.centerPx.x), float(g.centerPx.y)};
    for (int a = 0; a < 3; ++a) {
      const ImVec2 tip{float(g.tipPx[a].x), float(g.tipPx[a].y)};
      const float width = tools_.gizmoAxis() == a ? 4.0f : 2.0f;
      draw->AddLine(c, tip, colours[a], width);
      draw->AddCircleFilled(tip, 5.0f, colours[a]);
    }
    draw->AddCircle(c, 4.0f, IM_COL32(255, 255, 255, 200));
  }
  if (tools_.mode() == ToolMode::HandleBox) {
    const glm::dvec2 a = tools_.pressPosition();
    const glm::dvec2 b = tools_.cursor();
    draw->AddRect({float(std::min(a.x, b.x)), float(std::min(a.y, b.y))},
                  {float(std::max(a.x, b.x)), float(std::max(a.y, b.y))},
                  IM_COL32(255, 160, 60, 255), 0.0f, 0, 2.0f);
  }
}

}  // namespace engine::ui

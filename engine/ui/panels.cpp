// The editor's Dear ImGui panels. The layout follows the window, leaving the centre free:
//   toolbox   left column, c = clamp(0.18 w, 200, 230) px wide, as tall as its content: five
//             sections under headers, as many open as the window's height has room for
//             (ToolboxSections), so that no tool is ever scrolled out of reach
//   tutorial  top strip between the columns, translucent, clicks pass through
//   profiler  right column, c wide; starts collapsed to its title bar when w < 900
//   status    bottom line: the vertex under the cursor and what last happened; clicks pass
// Each panel can be collapsed; TAB hides them all. Clicks go to a panel only where one was
// drawn in the last frame (notePanels), so a hidden or collapsed panel never takes a click
// meant for the mesh.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include <imgui.h>
#include <imgui_internal.h>

#include "engine/ui/editor_app.hpp"
#include "engine/ui/keys.hpp"

namespace engine::ui {

namespace {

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

constexpr ImGuiWindowFlags kFixed = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize;
constexpr float kNarrow = 900.0f;            // below this width the profiler starts collapsed
constexpr double kConvergeTolerance = 1e-9;  // the Converge button's stopping rule

float columnWidth(float windowWidth) {
  return std::clamp(0.18f * windowWidth, 200.0f, 230.0f);
}

/// Puts the next button on this line when it fits, else on the next: a row of buttons that
/// wraps instead of running off a narrow column.
void flow(const char* nextLabel) {
  const ImGuiStyle& style = ImGui::GetStyle();
  const float width = ImGui::CalcTextSize(nextLabel, nullptr, true).x + 2 * style.FramePadding.x;
  const float right = ImGui::GetWindowPos().x + ImGui::GetWindowContentRegionMax().x;
  if (ImGui::GetItemRectMax().x + style.ItemSpacing.x + width <= right) ImGui::SameLine();
}

/// A column of fixed width as tall as its content, at most `maxHeight` (then it scrolls).
void placeColumn(float x, float width, float maxHeight) {
  ImGui::SetNextWindowPos({x, 0}, ImGuiCond_Always);
  ImGui::SetNextWindowSizeConstraints({width, 0}, {width, maxHeight});
}

const char* kEnergies[] = {"spokes", "spokes_and_rims", "sr_arap", "elements"};
const char* kWeights[] = {"cotan", "cotan_clamped", "uniform"};
const char* kBackends[] = {"cpu", "gpu"};

/// A button noted under its label for replays; true when pressed.
bool noteButton(WidgetNotes& notes, const char* label) {
  const bool pressed = ImGui::Button(label);
  notes.note(label);
  return pressed;
}

}  // namespace

void EditorApp::applyModelSettings() {
  const auto energy = arap::EnergyType(panels_.energy);
  const auto weights = arap::WeightType(panels_.weights);
  const std::string backend = kBackends[panels_.backend];
  const arap::ArapModel& model = session_.model();
  const bool sameModel = energy == model.energyType && weights == model.weightType;
  if (sameModel && (gpuStep_ != nullptr) == (panels_.backend == 1)) return;
  detachStep();
  auto r = session_.configure(energy, weights, backend);
  attachStep();
  panels_.backend = gpuStep_ ? 1 : 0;
  // A refused energy (sr_arap on a volume) leaves the model as it was: so do the combos.
  panels_.energy = int(session_.model().energyType);
  panels_.weights = int(session_.model().weightType);
  if (!r)
    setStatus(r.error().message, true);
  else
    setStatus(std::string("now ") + kBackends[panels_.backend] + ", " + kEnergies[panels_.energy] +
              ", " + kWeights[panels_.weights]);
}

void EditorApp::drawPanels() {
  if (screenshotFrame()) return;
  const float w = float(camera_.width);
  const float h = float(camera_.height);
  const float column = columnWidth(w);
  const float status = ImGui::GetFrameHeight();  // the status line's height
  const bool narrow = w < kNarrow;
  panels_.narrowChanged = narrow != panels_.narrow || panels_.narrowChanged;
  panels_.narrow = narrow;

  drawToolbox(column, h - status);

  // The tutorial strip: between the columns, as tall as its text. Clicks go through it to the
  // mesh (the home view puts the mesh under it).
  const float stripWidth = std::max(w - 2 * column - 4, 80.0f);
  ImGui::SetNextWindowPos({column + 2, 0}, ImGuiCond_Always);
  ImGui::SetNextWindowSizeConstraints({stripWidth, 0}, {stripWidth, h * 0.3f});
  ImGui::SetNextWindowBgAlpha(0.45f);
  ImGui::Begin("Next step", nullptr,
               kFixed | ImGuiWindowFlags_NoInputs | ImGuiWindowFlags_AlwaysAutoResize |
                   ImGuiWindowFlags_NoCollapse);
  ImGui::TextWrapped("%s", tools_.hint(session_.state()).c_str());
  ImGui::TextDisabled("F1 or ?: keys and mouse");
  ImGui::End();

  if (panels_.narrowChanged) ImGui::SetNextWindowCollapsed(narrow, ImGuiCond_Always);
  panels_.narrowChanged = false;
  placeColumn(w - column, column, h - status);
  ImGui::Begin("Profiler", nullptr, kFixed | ImGuiWindowFlags_AlwaysAutoResize);
  const double frameMs = frameHistory_.empty() ? 0.0 : double(frameHistory_.back());
  ImGui::Text("frame %.1f ms (%.0f fps)", frameMs, frameMs > 0 ? 1000.0 / frameMs : 0.0);
  ImGui::TextWrapped("%s", session_.localStep().name().c_str());
  ImGui::Text("local step %6.2f ms", lastStep_.localMs);
  ImGui::Text("solve      %6.2f ms", lastStep_.solveMs);
  const render::PassTimes& t = presenter_->renderer().lastPassTimes();
  ImGui::Text("gpu normals %5.2f ms", t.normals);
  ImGui::Text("gpu scene   %5.2f ms", t.scene);
  ImGui::Text("gpu ssao    %5.2f ms", t.ssao);
  ImGui::Text("gpu blur    %5.2f ms", t.blur);
  ImGui::Text("gpu final   %5.2f ms", t.composite);
  const float plotWidth = ImGui::GetContentRegionAvail().x;
  if (!frameHistory_.empty())
    ImGui::PlotLines("##frame", frameHistory_.data(), int(frameHistory_.size()), 0, "frame ms",
                     0.0f, FLT_MAX, {plotWidth, 60});
  // The energy as a fraction of collapsing every edge (0: rigid), and its change since the
  // current or last drag began: numbers a user can judge, unlike the raw sum.
  ImGui::Text("energy %.4g", lastStep_.energy);
  if (session_.restEnergy() > 0) {
    ImGui::Text("  = %.3g %% of the rest edges'", 100.0 * lastStep_.energy / session_.restEnergy());
    if (dragStartEnergy_ >= 0)
      ImGui::Text("  %+.3g %% since the drag began",
                  100.0 * (lastStep_.energy - dragStartEnergy_) / session_.restEnergy());
  }
  if (!energyHistory_.empty())
    ImGui::PlotLines("##energy", energyHistory_.data(), int(energyHistory_.size()), 0, "energy",
                     FLT_MAX, FLT_MAX, {plotWidth, 80});
  ImGui::TextWrapped("undo: %zu/%zu %s", session_.undoStack().position(),
                     session_.undoStack().size(), session_.undoStack().undoName().c_str());
  if (const arap::System* system = session_.solver().system()) {
    // The seed's view of the system: L_ff before factorization, and the factor L after.
    ImGui::TextWrapped("L_ff %zu nz   L %zu nz", system->matrixNonZeros(),
                       system->factorNonZeros());
    const float side = std::floor((plotWidth - ImGui::GetStyle().ItemSpacing.x) / 2);
    drawSparsity(system->matrixPattern(), side);
    ImGui::SameLine();
    drawSparsity(system->factorPattern(), side);
  }
  ImGui::End();
}

void EditorApp::drawToolbox(float column, float maxHeight) {
  placeColumn(0, column, maxHeight);
  // Rows a little tighter than ImGui's default (frame padding 3, item spacing 4): all five
  // sections then fit a 1280×800 window.
  const ImGuiStyle& style = ImGui::GetStyle();
  ImGui::PushStyleVar(ImGuiStyleVar_FramePadding, {style.FramePadding.x, 2.0f});
  ImGui::PushStyleVar(ImGuiStyleVar_ItemSpacing, {style.ItemSpacing.x, 3.0f});
  ImGui::Begin("Toolbox", nullptr, kFixed | ImGuiWindowFlags_AlwaysAutoResize);
  // Fields as wide as the column allows beside labels of up to ~70 px ("iter/frame").
  ImGui::PushItemWidth(std::floor(column - 90.0f));
  ImGui::TextWrapped("%zu vertices, %zu faces", session_.model().rest.vertexCount(),
                     session_.model().rest.faceCount());
  // Each section under a header; ToolboxSections keeps the open ones within the window.
  std::array<float, kSectionCount> bodies{};
  const auto section = [&](Section which, const char* label, void (EditorApp::*body)()) {
    ToolboxSections& sections = panels_.sections;
    ImGui::SetNextItemOpen(sections.open(which), ImGuiCond_Always);
    const bool open = ImGui::CollapsingHeader(label);
    widgets_.note(label);
    sections.setOpen(which, open);
    if (!open) return;
    const float top = ImGui::GetCursorPosY();
    (this->*body)();
    bodies[std::size_t(which)] = ImGui::GetCursorPosY() - top;
  };
  section(Section::Solver, "Solver", &EditorApp::drawSolverSection);
  section(Section::Handles, "Handles", &EditorApp::drawHandlePanel);
  section(Section::Tools, "Tools", &EditorApp::drawToolsSection);
  section(Section::View, "View", &EditorApp::drawViewSection);
  section(Section::Files, "Files", &EditorApp::drawFilesSection);
  ImGui::PopItemWidth();
  const float height = ImGui::GetCursorPosY() - style.ItemSpacing.y + style.WindowPadding.y;
  ImGui::End();
  ImGui::PopStyleVar(2);
  // Measured as drawn this frame; a section closed or opened here shows from the next one.
  panels_.sections.fit(height, maxHeight, bodies);
}

void EditorApp::drawSolverSection() {
  const char* ellipsis = panels_.fullFont ? "\u2026" : "...";
  // The solve runs on its own thread until converged; these set how it stops and how fast.
  // In arap::Acceleration's order.
  static const char* const kAccelerations[] = {"none", "anderson", "lbfgs"};
  int acceleration = static_cast<int>(session_.solver().acceleration());
  if (comboNoted(widgets_, "acceleration", acceleration, kAccelerations, 3))
    session_.solver().setAcceleration(static_cast<arap::Acceleration>(acceleration));
  float tolerance = float(tolerance_);
  if (ImGui::InputFloat("tolerance", &tolerance, 0, 0, "%.1e"))
    tolerance_ = std::max(0.0, double(tolerance));
  widgets_.note("tolerance");
  bool changed = comboNoted(widgets_, "backend", panels_.backend, kBackends, 2);
  changed |= comboNoted(widgets_, "energy", panels_.energy, kEnergies, 4);
  changed |= comboNoted(widgets_, "weights", panels_.weights, kWeights, 3);
  if (session_.model().energyType == arap::EnergyType::SrArap) {
    float alpha = float(session_.srAlpha());
    // Applied when the slider is let go: each change rebuilds the model and its factor.
    ImGui::SliderFloat("sr alpha", &alpha, 0.0f, 1.0f, "%.3f", ImGuiSliderFlags_Logarithmic);
    if (ImGui::IsItemEdited()) session_.setSrAlpha(alpha);
    changed |= ImGui::IsItemDeactivatedAfterEdit();
    widgets_.note("sr alpha");
  }
  if (changed) applyModelSettings();
  ImGui::Separator();
  // The solver's state changes on its own (a factor lands, the solve converges): its lines sit
  // in a box of fixed height so that the widgets below never move under a cursor or a click.
  ImGui::BeginChild("solver state", {0, 3 * ImGui::GetTextLineHeightWithSpacing()}, false,
                    ImGuiWindowFlags_NoScrollbar);
  if (session_.solver().rebuilding())
    ImGui::TextColored({1.0f, 0.8f, 0.3f, 1.0f}, "rebuilding factor%s", ellipsis);
  else if (session_.solver().converging())
    ImGui::TextColored({0.5f, 0.8f, 1.0f, 1.0f}, "converging: iteration %d, residual %.1e of %.0e",
                       session_.solver().iterations(), session_.solver().residual(),
                       session_.solver().convergeTolerance());
  else if (session_.solver().converged())
    ImGui::TextWrapped("converged after %d iterations", session_.solver().iterations());
  else if (session_.solver().following())
    ImGui::TextWrapped("solving (%zu free), iteration %d",
                       session_.solver().system() ? session_.solver().system()->freeCount() : 0,
                       session_.solver().iterations());
  else
    ImGui::TextWrapped("idle: %s", session_.solver().status().c_str());
  if (const arap::System* s = session_.solver().system())
    ImGui::TextWrapped("%s, factor %.0f ms", s->solverName().c_str(), s->factorizeMs());
  ImGui::EndChild();
}

void EditorApp::drawToolsSection() {
  const char* ellipsis = panels_.fullFont ? "\u2026" : "...";
  if (noteButton(widgets_, "Lasso (R)")) tools_.onKey(kKeyR, kPress, 0);
  flow("Brush (B)");
  // Lit while the brush is the left button's tool.
  const bool brushOn = tools_.brushOn();
  if (brushOn)
    ImGui::PushStyleColor(ImGuiCol_Button, ImGui::GetStyleColorVec4(ImGuiCol_ButtonActive));
  if (noteButton(widgets_, "Brush (B)")) tools_.onKey(kKeyB, kPress, 0);
  if (brushOn) ImGui::PopStyleColor();
  flow("New handle (N)");
  if (noteButton(widgets_, "New handle (N)")) tools_.onKey(kKeyN, kPress, 0);
  ImGui::BeginDisabled(!session_.undoStack().canUndo());
  if (noteButton(widgets_, "Undo")) undo();
  ImGui::EndDisabled();
  flow("Redo");
  ImGui::BeginDisabled(!session_.undoStack().canRedo());
  if (noteButton(widgets_, "Redo")) redo();
  ImGui::EndDisabled();
  flow("Home (F)");
  if (noteButton(widgets_, "Home (F)")) homeView();
  // Converges on the session's thread while frames keep coming (the solver state box shows
  // how far it is); a second press stops it.
  if (noteButton(widgets_, "Converge")) {
    SolverDriver& solver = session_.solver();
    if (solver.converging()) {
      solver.stopConverge();
      setStatus("converge stopped after " + std::to_string(solver.iterations()) + " iterations");
    } else {
      solver.startConverge(kConvergeTolerance);
      setStatus(solver.converging() ? std::string("converging") + ellipsis
                                    : "nothing to converge: " + solver.status());
    }
  }
  flow("Reset pose");
  if (noteButton(widgets_, "Reset pose")) {
    session_.solver().resetPose();
    poseDirty_ = true;
    setStatus("pose reset to rest");
  }
  if (noteButton(widgets_, "Reset constraints")) resetConstraints();
  if (brushOn) {  // only while it is in hand: one row less for the rest of the time
    float radius = float(tools_.brushRadius());
    if (ImGui::SliderFloat("brush", &radius, float(ToolController::kMinBrushRadius),
                           float(ToolController::kMaxBrushRadius), "%.0f px",
                           ImGuiSliderFlags_Logarithmic))
      tools_.setBrushRadius(radius);
    widgets_.note("brush radius");
  }
}

void EditorApp::drawViewSection() {
  ImGui::Checkbox("SSAO", &panels_.ssao);
  widgets_.note("SSAO");
  flow("[] rest wire");
  ImGui::Checkbox("rest wire", &settings_.showRest);
  widgets_.note("rest wire");
  ImGui::Checkbox("cheaper frames while moving", &panels_.lightWhileDragging);
  widgets_.note("no SSAO while dragging");
  ImGui::Checkbox("wireframe (L)", &settings_.showWire);
  widgets_.note("wireframe");
  ImGui::Checkbox("distortion map (M)", &panels_.distortion);
  widgets_.note("distortion map");
  // A surface has no inside to show: no slice switch.
  if (slice_.available()) {
    bool slice = slice_.on();
    if (ImGui::Checkbox("slice (K)", &slice)) toggleSlice();
    widgets_.note("slice");
    if (slice_.on()) drawSliceControls();
  }
  if (noteButton(widgets_, "Screenshot (F12)")) requestScreenshot();
}

void EditorApp::drawFilesSection() {
  const char* ellipsis = panels_.fullFont ? "\u2026" : "...";
  if (noteButton(widgets_, (std::string("Open") + ellipsis + "##open").c_str()))
    browser_.open(FileBrowser::Mode::Open, session_.meshPath().has_parent_path()
                                               ? session_.meshPath().parent_path()
                                               : std::filesystem::path());
  widgets_.note("Open");
  flow("Save as...");
  if (noteButton(widgets_, (std::string("Save as") + ellipsis + "##saveas").c_str()))
    browser_.open(FileBrowser::Mode::SaveAs,
                  std::filesystem::absolute(panels_.scenarioPath).parent_path(),
                  std::filesystem::path(panels_.scenarioPath).filename().string());
  widgets_.note("Save as");
  ImGui::PushItemWidth(-1);
  ImGui::InputText("##mesh", panels_.meshPath, sizeof panels_.meshPath);
  widgets_.note("mesh path");
  if (noteButton(widgets_, "Save mesh")) {
    const auto path = std::filesystem::absolute(panels_.meshPath);
    auto r = session_.saveMesh(path);
    setStatus(r ? "saved " + path.string() : r.error().message, !r);
  }
  ImGui::InputText("##scenario", panels_.scenarioPath, sizeof panels_.scenarioPath);
  widgets_.note("scenario path");
  if (noteButton(widgets_, "Save scenario (Ctrl+S)")) saveCurrent();
  widgets_.note("Save scenario");
  ImGui::PopItemWidth();
  if (session_.undoStack().dirty()) ImGui::TextColored({1.0f, 0.6f, 0.4f, 1.0f}, "unsaved changes");
  ImGui::TextDisabled("autosave:");
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("%s", autosavePath_.string().c_str());
  ImGui::PopStyleColor();
}

void EditorApp::drawHandlePanel() {
  ImGui::Text("handles: %zu (current %d)", session_.state().handles.size(),
              session_.state().currentHandle + 1);
  if (session_.state().handles.empty()) return;
  int group =
      std::clamp(session_.state().currentHandle, 0, int(session_.state().handles.size()) - 1) + 1;
  if (ImGui::SliderInt("group", &group, 1, int(session_.state().handles.size())))
    session_.state().currentHandle = group - 1;
  session_.state().currentHandle = group - 1;
  const EditState snapshot = session_.state();
  arap::RigidTransform& t = session_.state().handles[std::size_t(group - 1)].transform;
  // Each widget edits live; letting go of it makes one undo entry.
  const auto track = [&](bool edited, const char* name) {
    if (ImGui::IsItemActivated()) {
      gizmoBefore_ = snapshot;
      gizmoPoseBefore_ = session_.pose();
    }
    if (edited) stateChanged();
    if (ImGui::IsItemDeactivatedAfterEdit()) commit(name, gizmoBefore_, gizmoPoseBefore_);
  };
  const float speed = float(renderMesh_->restBounds().radius() * 0.004);
  float move[3] = {float(t.translate.x()), float(t.translate.y()), float(t.translate.z())};
  // The three fields get the column's whole width so that their numbers are not cut.
  ImGui::TextUnformatted("move");
  ImGui::SetNextItemWidth(-1);
  const bool moved = ImGui::DragFloat3("##move", move, speed, 0, 0, "%.3f");
  widgets_.note("move");
  if (moved) t.translate = Eigen::Vector3d(move[0], move[1], move[2]);
  track(moved, "move handle");
  // Turns made with the rings may be about any axis; the combo offers the world axes.
  const Eigen::Vector3d unit = t.axis.normalized();
  int axis = unit.isApprox(Eigen::Vector3d::UnitX())   ? 0
             : unit.isApprox(Eigen::Vector3d::UnitY()) ? 1
             : unit.isApprox(Eigen::Vector3d::UnitZ()) ? 2
                                                       : 3;
  const char* axes[] = {"x", "y", "z", "other"};
  if (comboNoted(widgets_, "axis", axis, axes, 3) && axis < 3) {
    const EditState before = session_.state();
    t.axis = Eigen::Vector3d::Unit(axis);
    commit("rotation axis", before, session_.pose());
  }
  float degrees = float(t.degrees);
  const bool turned = ImGui::SliderFloat("degrees", &degrees, -180.0f, 180.0f, "%.1f");
  widgets_.note("degrees");
  if (turned) t.degrees = degrees;
  track(turned, "rotate handle");
}

void EditorApp::drawQuitDialog() {
  ImGui::OpenPopup("Unsaved changes");
  if (!ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize))
    return;
  ImGui::Text("The edit has changes that are not saved as a scenario.");
  if (ImGui::Button("Save scenario and quit")) {
    const auto path = std::filesystem::absolute(panels_.scenarioPath);
    auto r = session_.saveScenario(path);
    setStatus(r ? "saved " + path.string() : r.error().message, !r);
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

void EditorApp::drawStatusLine() {
  if (screenshotFrame()) return;
  const float w = float(camera_.width);
  const float h = float(camera_.height);
  const float height = ImGui::GetFrameHeight();
  ImGui::SetNextWindowPos({0, h - height}, ImGuiCond_Always);
  ImGui::SetNextWindowSize({w, height}, ImGuiCond_Always);
  ImGui::SetNextWindowBgAlpha(0.6f);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, {6, 3});
  ImGui::Begin("##status", nullptr,
               kFixed | ImGuiWindowFlags_NoInputs | ImGuiWindowFlags_NoTitleBar |
                   ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoSavedSettings);
  std::string left;
  if (hover_) {
    const auto& p = session_.pose().row(Eigen::Index(hover_->vertex));
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "vertex %u at (%.4g, %.4g, %.4g)", hover_->vertex, p(0),
                  p(1), p(2));
    left = buffer;
    const int group = handleOf(session_.state(), hover_->vertex);
    if (group >= 0)
      left += ", handle " + std::to_string(group + 1);
    else if (session_.state().region.size() == session_.model().rest.vertexCount())
      left += session_.state().region[hover_->vertex] ? ", free" : ", fixed";
    if (panels_.distortion && hover_->vertex < vertexEnergy_.size())
      left += ", energy " + std::to_string(vertexEnergy_[hover_->vertex]);
  }
  ImGui::TextUnformatted(left.c_str());
  if (!status_.text.empty()) {
    ImGui::SameLine(left.empty() ? 0.0f : std::max(ImGui::GetCursorPosX() + 24, w * 0.4f));
    const ImVec4 colour =
        status_.error ? ImVec4{1.0f, 0.45f, 0.35f, 1.0f} : ImVec4{0.75f, 0.9f, 1.0f, 1.0f};
    ImGui::TextColored(colour, "%s", status_.text.c_str());
  }
  ImGui::End();
  ImGui::PopStyleVar();
}

void EditorApp::drawHelp() {
  struct Row {
    const char* keys;
    const char* action;
  };
  static constexpr Row kRows[] = {
      {"R, left clicks, ENTER", "lasso the region that may deform (SPACE closes too, ESC drops)"},
      {"Shift / Ctrl + lasso", "add to / subtract from the region"},
      {"B, left drag", "brush visible vertices into the region (Ctrl: out; B or ESC: done)"},
      {"C held + brush", "into the current handle instead (Ctrl+C: out of the handles)"},
      {"[ / ]", "smaller / larger brush"},
      {"C + click or drag", "add the vertex / visible vertices in a rectangle to the handle"},
      {"N", "start a new handle group"},
      {"left drag a handle vertex", "move its group in the view plane"},
      {"left drag a gizmo arrow", "move the group along that axis (Shift: turn about it)"},
      {"left drag a gizmo ring", "turn the group about the ring's axis"},
      {"right drag", "orbit about the point under the cursor (else the mesh's centre)"},
      {"middle drag", "pan"},
      {"wheel", "zoom towards the point under the cursor"},
      {"W A S D (held)", "fly forward, left, back, right"},
      {"F", "home view"},
      {"Ctrl+Z / Ctrl+Shift+Z", "undo / redo"},
      {"Ctrl+S", "save the scenario (toolbox path)"},
      {"Ctrl+Shift+S", "save as (scenario .json, or the deformed mesh)"},
      {"Ctrl+O, or drop a file", "open a mesh or a scenario"},
      {"M", "distortion map: each vertex's share of the energy"},
      {"L", "wireframe of the deformed mesh"},
      {"K", "slice a volume: the tets behind a plane across the view (View: side, offset)"},
      {"F12", "screenshot of the view (PNG beside the scenario or mesh)"},
      {"TAB", "hide or show the panels"},
      {"F1 or ?", "this help"},
  };
  if (screenshotFrame()) return;
  const float w = float(camera_.width);
  const float h = float(camera_.height);
  ImGui::SetNextWindowPos({0.5f * w, 0.5f * h}, ImGuiCond_Always, {0.5f, 0.5f});
  ImGui::SetNextWindowSizeConstraints({0, 0}, {w - 16, h - 16});
  ImGui::SetNextWindowBgAlpha(0.9f);
  ImGui::Begin("Keys and mouse (F1 or ? closes)", nullptr,
               kFixed | ImGuiWindowFlags_NoInputs | ImGuiWindowFlags_AlwaysAutoResize |
                   ImGuiWindowFlags_NoCollapse);
  if (ImGui::BeginTable("keys", 2, ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV)) {
    for (const auto& row : kRows) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextColored({1.0f, 0.85f, 0.5f, 1.0f}, "%s", row.keys);
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(row.action);
    }
    ImGui::EndTable();
  }
  ImGui::End();
}

void EditorApp::drawBrowser() {
  const auto chosen = browser_.draw(widgets_, float(camera_.width), float(camera_.height));
  if (!chosen) return;
  if (browser_.mode() == FileBrowser::Mode::Open) {
    if (auto r = openFile(*chosen); !r) setStatus(r.error().message, true);
  } else if (auto r = saveAs(*chosen); !r) {
    setStatus(r.error().message, true);
  }
}

void EditorApp::notePanels() {
  // Every window ImGui drew this frame that takes input (popups and the browser included),
  // clipped to the window; the next frame's clicks are tested against these.
  panelRects_.clear();
  modalOpen_ = ImGui::GetTopMostPopupModal() != nullptr;
  const ImGuiContext& g = *ImGui::GetCurrentContext();
  const float w = float(camera_.width);
  const float h = float(camera_.height);
  for (const ImGuiWindow* window : g.Windows) {
    if (!window->Active || window->Hidden || (window->Flags & ImGuiWindowFlags_NoInputs) ||
        (window->Flags & ImGuiWindowFlags_ChildWindow))
      continue;
    PanelRect r{std::max(0.0f, window->Pos.x), std::max(0.0f, window->Pos.y),
                std::min(w, window->Pos.x + window->Size.x),
                std::min(h, window->Pos.y + window->Size.y)};
    if (r.x1 > r.x0 && r.y1 > r.y0) panelRects_.push_back(r);
  }
}

}  // namespace engine::ui

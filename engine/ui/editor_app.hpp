#pragma once
// The editor application: wires a window (GLFW), a Presenter (Vulkan: swapchain, frames,
// readback), an EditSession (model, local step, solver driver, undo, load and save; no window),
// the tools and the Dear ImGui panels. Nothing global; GLFW callbacks reach it through the
// window's user pointer, and replayed events take the same path (onEvent).
#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arap/local_step.hpp"
#include "engine/gpu/gpu_local_step.hpp"
#include "engine/render/frame_quality.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/renderer.hpp"
#include "engine/ui/edit_session.hpp"
#include "engine/ui/editor.hpp"
#include "engine/ui/file_browser.hpp"
#include "engine/ui/imgui_input.hpp"
#include "engine/ui/presenter.hpp"
#include "engine/ui/profile.hpp"
#include "engine/ui/recovery.hpp"
#include "engine/ui/script.hpp"
#include "engine/ui/slice.hpp"
#include "engine/ui/toolbox_sections.hpp"
#include "engine/ui/tools.hpp"
#include "engine/ui/widget_notes.hpp"

struct GLFWwindow;

namespace engine::ui {

/// glfwInit / glfwTerminate.
struct GlfwSession {
  GlfwSession();
  ~GlfwSession();
  GlfwSession(const GlfwSession&) = delete;
  GlfwSession& operator=(const GlfwSession&) = delete;
};

struct WindowDeleter {
  void operator()(GLFWwindow* window) const;
};

/// The ImGui context (its Vulkan backend belongs to the Presenter; input comes from onEvent,
/// not a platform backend).
struct ImGuiContextOwner {
  ImGuiContextOwner() = default;
  ~ImGuiContextOwner();
  ImGuiContextOwner(const ImGuiContextOwner&) = delete;
  ImGuiContextOwner& operator=(const ImGuiContextOwner&) = delete;
  bool created = false;
};

struct PanelState {
  bool visible = true;
  char meshPath[256] = "edited.obj";
  char scenarioPath[256] = "edited.json";
  int backend = 0;  // 0 cpu, 1 gpu
  int energy = 0;   // EnergyType
  int weights = 1;  // WeightType (cotan_clamped: never a negative energy)
  bool ssao = true;
  // While the mesh or the view moves: one sample and no SSAO (on lavapipe the scene pass of a
  // 12k mesh then costs a fifth).
  bool lightWhileDragging = true;
  bool distortion = false;  // colour the mesh by each vertex's share of the energy
  bool help = false;        // the key-help overlay (F1 or ?)
  bool fullFont = false;    // DejaVu Sans loaded: "…" and friends can be printed
  bool narrow = false;      // the layout of the last frame was the narrow one
  bool narrowChanged = true;
  ToolboxSections sections;  // which of the toolbox's sections are open
};

/// What the status line at the bottom says, beside the hovered vertex.
struct StatusLine {
  std::string text;
  bool error = false;
};

/// A screen rectangle taken by a panel in the last frame (clicks there go to the panel).
struct PanelRect {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(double x, double y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

class EditorApp final : public ToolHost {
 public:
  explicit EditorApp(const EditorOptions& options);
  ~EditorApp() override;
  arap::Result<void> init();
  arap::Result<void> run();

  // GLFW callbacks: a person's input, made into InputEvents for onEvent.
  static void keyCallback(GLFWwindow* window, int key, int scancode, int action, int mods);
  static void mouseButtonCallback(GLFWwindow* window, int button, int action, int mods);
  static void cursorCallback(GLFWwindow* window, double x, double y);
  static void scrollCallback(GLFWwindow* window, double dx, double dy);
  static void charCallback(GLFWwindow* window, unsigned int codepoint);
  static void dropCallback(GLFWwindow* window, int count, const char** paths);

  // ToolHost
  render::Camera& camera() override { return camera_; }
  void homeView() override;
  const arap::Mesh& rest() const override { return session_.model().rest; }
  const arap::Positions& pose() const override { return session_.pose(); }
  const arap::Triangles& surface() const override {
    return slice_.on() ? slice_.faces() : rest().triangles;
  }
  EditState& state() override { return session_.state(); }
  void stateChanged() override;
  void commit(const std::string& name, const EditState& before,
              const arap::Positions& poseBefore) override;
  void undo() override;
  void redo() override;
  bool planar() const override { return session_.model().dimension == 2; }

 private:
  arap::Result<std::unique_ptr<arap::LocalStep>> makeLocalStep(const arap::ArapModel& model,
                                                               const std::string& backend);
  /// Around a change of the session's local step (a mesh opened, another backend): detachStep
  /// waits for the device to finish every frame that may still use the old step's buffers and
  /// drops the distortion map's step made for the old mesh; attachStep marks the pose and the
  /// flags for upload and names the new step in the profile.
  void detachStep();
  void attachStep();
  arap::Result<void> createWindow();
  void initImGui();
  void loadFont();
  bool vsync() const;
  bool wantsMouse(double x, double y) const;
  void record(InputEvent event);
  void onEvent(const InputEvent& event);  // recorded, fed to ImGui, then to the tools
  void dispatch(const InputEvent& event);
  bool frame();
  void updateFlags();
  void poseChanged();
  /// The vertex normals of the drawn surface, for the handle points' facing test.
  void updateVertexNormals();
  void updateHover();

  // Panels and overlays (panels.cpp, viewport_overlay.cpp).
  void drawPanels();
  /// The toolbox column, at most `maxHeight` tall, and its sections (panels.cpp).
  void drawToolbox(float column, float maxHeight);
  void drawSolverSection();
  void drawHandlePanel();
  void drawToolsSection();
  void drawViewSection();
  void drawSliceControls();
  void drawFilesSection();
  void drawQuitDialog();
  void drawStatusLine();
  void drawHelp();
  void drawBrowser();
  void notePanels();
  void drawOverlay();
  void drawPoints(ImDrawList* draw);
  void drawDistortion(ImDrawList* draw);
  void drawGizmo(ImDrawList* draw);
  void applyModelSettings();
  void resetConstraints();

  // Files (editor_files.cpp).
  /// Replaces the mesh (and edit, for a scenario) with a file's: Open…, drag-and-drop.
  arap::Result<void> openFile(const std::filesystem::path& path);
  /// Save as…: a scenario for .json, else the deformed mesh.
  arap::Result<void> saveAs(const std::filesystem::path& path);
  /// Ctrl+S: the scenario to the toolbox's scenario path.
  void saveCurrent();
  void setStatus(std::string text, bool error = false);

  EditorOptions options_;
  std::optional<Script> script_;
  std::size_t nextEvent_ = 0;
  bool dispatching_ = false;  // a replayed event is being handed to the callbacks
  Script recorded_;
  Profile profile_;
  // Per frame slot, the profile sample of the frame last recorded there (its GPU times arrive
  // when the slot comes round again); SIZE_MAX: none.
  using SlotSamples = std::array<std::size_t, Presenter::kFramesInFlight>;
  SlotSamples slotSample_ = [] {
    SlotSamples none;
    none.fill(SIZE_MAX);
    return none;
  }();

  // Declared in creation order; destroyed in reverse: the session (whose GPU step works on the
  // mesh's device buffers) before the mesh, both before the presenter (their device), the
  // presenter (ImGui's Vulkan backend) before the ImGui context, the window before
  // glfwTerminate.
  std::optional<GlfwSession> glfw_;  // started once the input has loaded
  std::unique_ptr<GLFWwindow, WindowDeleter> window_;
  ImGuiContextOwner imgui_;
  std::unique_ptr<Presenter> presenter_;
  std::unique_ptr<render::RenderMesh> renderMesh_;
  // A sliced volume's cut solid, drawn instead of renderMesh_ while the slice is on: a mesh of
  // its own, since its triangles differ (its positions are the same pose). One it replaced
  // waits in retiredMeshes_ until no frame in flight can still draw it.
  std::unique_ptr<render::RenderMesh> sliceMesh_;
  struct RetiredMesh {
    std::unique_ptr<render::RenderMesh> mesh;
    int lastFrame = 0;  // the last frame that may have drawn it
  };
  std::vector<RetiredMesh> retiredMeshes_;
  EditSession session_;
  GpuLocalStep* gpuStep_ = nullptr;  // the session's local step when it runs on the GPU

  render::Camera camera_;
  ToolController tools_{*this};
  PanelState panels_;
  render::FrameSettings settings_;
  render::RestTracker restTracker_;  // full-quality frames once the mesh and view are still
  int frame_ = 0;
  bool quit_ = false;
  bool flagsDirty_ = true;
  bool poseDirty_ = true;
  std::string screenshotPath_;
  StepStats lastStep_;
  double tolerance_ = arap::kDefaultTolerance;
  std::vector<float> energyHistory_;
  std::vector<float> frameHistory_;

  // Feedback.
  ImGuiInput imguiInput_;
  WidgetNotes widgets_;
  std::vector<PanelRect> panelRects_;  // where the panels were drawn last frame
  bool modalOpen_ = false;             // a modal popup takes every click
  StatusLine status_;
  FileBrowser browser_;
  std::string scriptError_;  // a replay asked for something that is not there
  render::Bounds poseBounds_;
  std::vector<glm::vec3> vertexNormals_;  // of the pose, for the handle points' facing test
  std::optional<SurfaceHit> hover_;
  glm::dvec2 hoverCursor_{-1.0};
  render::Camera hoverCamera_;
  int poseVersion_ = 0, hoverPoseVersion_ = -1, distortionVersion_ = -1;
  std::unique_ptr<arap::LocalStep> distortionStep_;  // CPU fit for the colour map
  std::vector<double> vertexEnergy_;
  bool wasDragging_ = false;
  double dragStartEnergy_ = -1;  // energy when the current (or last) handle drag began

  // Crash recovery (recovery.hpp, editor_files.cpp): the editing state is written to
  // recovery_.path() every few seconds while it changes; at start, an autosave a run that
  // ended unexpectedly left is offered in a modal (Restore / Discard).
  std::optional<Recovery> recovery_;    // none in a replay that gives no --autosave
  std::filesystem::path autosavePath_;  // as the Files panel shows it ("off" when there is none)
  AutosaveContent autosaved_;           // what the autosave on disk holds (or the file opened)
  std::chrono::steady_clock::time_point lastAutosave_;  // last look at whether to write
  void startRecovery();
  /// Writes the autosave when the edit differs from what it holds: every few seconds, or now
  /// with `force`.
  arap::Result<void> autosave(bool force = false);
  void drawRecoveryDialog();
  /// Opens the autosave's mesh when it is not the one open, then its edit as one undoable step.
  arap::Result<void> restoreAutosave(const std::filesystem::path& path);
  /// Replaces the mesh and edit with a document's (openFile, restoreAutosave).
  arap::Result<void> openDocument(Document doc, const std::string& name);
  std::string recoveryError_;  // why the last Restore failed (shown in the modal)
  std::chrono::steady_clock::time_point lastFrameStart_ = std::chrono::steady_clock::now();
  bool quitDialog_ = false;  // the window asked to close with unsaved changes
  bool quitConfirmed_ = false;
  EditState gizmoBefore_;  // state when a handle-transform widget became active
  arap::Positions gizmoPoseBefore_;

  // The slice (editor_slice.cpp): K or the View section's switch, on a volume only; a plane
  // across x, y or z whose near side is cut away, the tets behind it drawn as a solid.
  void toggleSlice();
  /// After a change of the pose or of the slice: the kept tets again, and the slice's mesh
  /// made again when they changed, else given the pose.
  void updateSlice();
  /// Frees the retired meshes that no frame in flight draws any longer.
  void freeRetiredMeshes();
  void retire(std::unique_ptr<render::RenderMesh> mesh);
  const render::RenderMesh& drawnMesh() const { return sliceMesh_ ? *sliceMesh_ : *renderMesh_; }
  Slice slice_;
  bool sliceDirty_ = false;                // switched or moved: updateSlice in the next upload
  std::vector<render::VertexFlag> flags_;  // as last uploaded, for a slice mesh made later

  // Brush, wireframe and screenshots (panels.cpp, viewport_overlay.cpp, editor_input.cpp). The
  // wireframe is settings_.showWire. A screenshot (F12, the toolbox) is the next frame without
  // the panels and the cursor's marks, written beside the scenario or mesh.
  void selectionChanged() override { flagsDirty_ = true; }
  void requestScreenshot();
  /// This frame is the screenshot's (a replay's screenshot event in the same frame goes first).
  bool screenshotFrame();
  /// After present(), with its result: the status line tells where the screenshot went.
  void reportScreenshot(const arap::Result<void>& written);
  /// The first free "STEM_screenshot_NNN.png" beside the scenario (an absolute scenario path:
  /// one opened or saved), else the mesh file, else in the working folder.
  arap::Result<std::filesystem::path> nextScreenshotPath() const;
  void drawBrush(ImDrawList* draw);
  int screenshotAt_ = -1;  // the frame to take, or -1
  std::filesystem::path screenshotFile_;
};

}  // namespace engine::ui

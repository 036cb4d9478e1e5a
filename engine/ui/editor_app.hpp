#pragma once
// The application context of the editor: owns the window, the Vulkan objects, the mesh, the
// solver, the tools and the panels' state. Nothing global; GLFW callbacks reach it through the
// window's user pointer, and replayed events call the same callbacks.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <vulkan/vulkan_raii.hpp>

#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "engine/gpu/buffer.hpp"
#include "engine/gpu/context.hpp"
#include "engine/gpu/gpu_local_step.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/frame_quality.hpp"
#include "engine/render/renderer.hpp"
#include "engine/ui/editor.hpp"
#include "engine/ui/profile.hpp"
#include "engine/ui/script.hpp"
#include "engine/ui/solver_driver.hpp"
#include "engine/ui/swapchain.hpp"
#include "engine/ui/tools.hpp"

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

/// ImGui context + GLFW and Vulkan backends; shut down in reverse on destruction.
struct ImGuiSession {
  ImGuiSession() = default;
  ~ImGuiSession();
  ImGuiSession(const ImGuiSession&) = delete;
  ImGuiSession& operator=(const ImGuiSession&) = delete;
  bool vulkan = false;
  bool glfw = false;
  bool context = false;
};

struct PanelState {
  bool visible = true;
  char meshPath[256] = "edited.obj";
  char scenarioPath[256] = "edited.json";
  int backend = 0;  // 0 cpu, 1 gpu
  int energy = 0;   // EnergyType
  int weights = 0;  // WeightType
  bool ssao = true;
  // While the mesh or the view moves: one sample and no SSAO (on lavapipe the scene pass of a
  // 12k mesh then costs a fifth).
  bool lightWhileDragging = true;
  std::string message;             // last save / load result
};

class EditorApp final : public ToolHost {
 public:
  explicit EditorApp(const EditorOptions& options);
  ~EditorApp() override;
  arap::Result<void> init();
  arap::Result<void> run();

  // GLFW callbacks; replay calls them directly.
  static void keyCallback(GLFWwindow* window, int key, int scancode, int action, int mods);
  static void mouseButtonCallback(GLFWwindow* window, int button, int action, int mods);
  static void cursorCallback(GLFWwindow* window, double x, double y);
  static void scrollCallback(GLFWwindow* window, double dx, double dy);
  static void charCallback(GLFWwindow* window, unsigned int codepoint);

  // ToolHost
  render::Camera& camera() override { return camera_; }
  void homeView() override;
  const arap::Mesh& rest() const override { return model_->rest; }
  const arap::Positions& pose() const override { return solver_->positions(); }
  EditState& state() override { return state_; }
  void stateChanged() override;
  void commit(const std::string& name, const EditState& before,
              const arap::Positions& poseBefore) override;
  void undo() override;
  void redo() override;

 private:
  arap::Result<void> loadInput();
  arap::Result<void> createWindowAndDevice();
  arap::Result<void> makeSolver(const std::string& backend);
  void initImGui();
  void recreateSwapchain();
  bool vsync() const;
  bool wantsMouse(double x, double y) const;
  void record(InputEvent event);
  void dispatch(const InputEvent& event);
  bool frame();
  void drawPanels();
  void drawOverlay();
  void renderFrame();
  void updateFlags();
  arap::Result<void> saveMesh(const std::filesystem::path& path);
  /// The editing state as a scenario; `markSaved`: the undo stack counts it as saved.
  arap::Result<void> saveScenario(const std::filesystem::path& path, bool markSaved = true);
  void autosave();
  void drawQuitDialog();
  void drawHandlePanel();
  void resetConstraints();
  void applyModelSettings();

  EditorOptions options_;
  std::optional<Script> script_;
  std::size_t nextEvent_ = 0;
  bool dispatching_ = false;  // a replayed event is being handed to the callbacks
  Script recorded_;
  Profile profile_;

  // Declared in creation order; destroyed in reverse (ImGui and the swapchain before the
  // device, the surface before the window, the window before glfwTerminate).
  std::optional<GlfwSession> glfw_;  // started once the input has loaded
  std::unique_ptr<GLFWwindow, WindowDeleter> window_;
  std::unique_ptr<gpu::Context> context_;
  vk::raii::SurfaceKHR surface_ = nullptr;
  vk::SurfaceFormatKHR surfaceFormat_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<arap::ArapModel> model_;
  std::unique_ptr<render::RenderMesh> renderMesh_;
  std::unique_ptr<arap::LocalStep> local_;
  GpuLocalStep* gpuStep_ = nullptr;  // local_ when it runs on the shared context
  std::unique_ptr<SolverDriver> solver_;
  std::unique_ptr<Swapchain> swapchain_;
  vk::raii::CommandPool commandPool_ = nullptr;
  vk::raii::CommandBuffer commandBuffer_ = nullptr;
  vk::raii::Semaphore imageAvailable_ = nullptr;
  vk::raii::Fence inFlight_ = nullptr;
  std::optional<gpu::Buffer> readback_;
  vk::raii::DescriptorPool imguiPool_ = nullptr;
  ImGuiSession imgui_;

  std::filesystem::path meshPath_;  // what the scenario's "mesh" names
  render::Camera camera_;
  EditState state_;
  UndoStack undo_;
  ToolController tools_{*this};
  PanelState panels_;
  render::FrameSettings settings_;
  render::RestTracker restTracker_;  // full-quality frames once the mesh and view are still
  int frame_ = 0;
  bool submitted_ = false;  // a frame is in flight (or finished) whose timings are unread
  bool quit_ = false;
  bool flagsDirty_ = true;
  bool poseDirty_ = true;
  std::string screenshotPath_;
  StepStats lastStep_;
  double tolerance_ = 0;
  std::vector<float> energyHistory_;
  std::vector<float> frameHistory_;
  // Crash recovery: the editing state is written here every few seconds while it changes.
  std::filesystem::path autosavePath_;
  std::size_t autosavedAt_ = 0;  // undo position last autosaved
  std::chrono::steady_clock::time_point lastAutosave_;
  std::chrono::steady_clock::time_point lastFrameStart_ = std::chrono::steady_clock::now();
  bool quitDialog_ = false;  // the window asked to close with unsaved changes
  bool quitConfirmed_ = false;
  EditState gizmoBefore_;  // state when a handle-transform widget became active
  arap::Positions gizmoPoseBefore_;
};

}  // namespace engine::ui

#include "engine/ui/editor_app.hpp"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "arap/trace.hpp"
#include "engine/gpu/backend_policy.hpp"

namespace engine::ui {

GlfwSession::GlfwSession() {
  if (!glfwInit()) throw std::runtime_error("GLFW could not start (is DISPLAY set?)");
}
GlfwSession::~GlfwSession() {
  glfwTerminate();
}
void WindowDeleter::operator()(GLFWwindow* window) const {
  glfwDestroyWindow(window);
}
ImGuiContextOwner::~ImGuiContextOwner() {
  if (created) ImGui::DestroyContext();
}

EditorApp::EditorApp(const EditorOptions& options)
    : options_(options), session_([this](const arap::ArapModel& model, const std::string& backend) {
        return makeLocalStep(model, backend);
      }) {}

EditorApp::~EditorApp() {
  // The GPU step and the mesh's buffers may still be read by the last frame.
  if (presenter_) presenter_->context().device().waitIdle();
}

arap::Result<void> EditorApp::init() {
  arap::trace::Scope scope("editor setup", "setup");
  if (!options_.replay.empty()) {
    auto script = loadScript(options_.replay);
    if (!script) return script.error();
    script_ = std::move(script.value());
    if (!options_.windowGiven && script_->hasWindowSize) {
      options_.width = script_->width;
      options_.height = script_->height;
    }
  }
  recorded_.width = options_.width;
  recorded_.height = options_.height;
  recorded_.hasWindowSize = true;
  std::optional<Document> doc;
  {
    arap::trace::Scope load("load", "load");
    auto read = readDocument(options_.input, options_.meshRoot);
    if (!read) return read.error();
    doc = std::move(read.value());
  }
  if (auto r = createWindow(); !r) return r;
  PresenterOptions po;
  po.validation = options_.validation;
  po.vsync = vsync();
  auto presenter = Presenter::create(window_.get(), po);
  if (!presenter) return presenter.error();
  presenter_ = std::move(presenter.value());

  // Ctrl+S saves an opened scenario back where it came from, as for one opened later.
  if (doc->constraints && !options_.input.empty())
    std::snprintf(panels_.scenarioPath, sizeof panels_.scenarioPath, "%s",
                  std::filesystem::absolute(options_.input).string().c_str());
  // The mesh on the device first: a GPU local step made by the session works on it.
  renderMesh_ = std::make_unique<render::RenderMesh>(presenter_->renderer(), doc->mesh);
  slice_.reset(doc->mesh);
  if (auto r = session_.open(std::move(*doc), options_.backend); !r) {
    if (options_.backend == "gpu") return r;
    setStatus(r.error().message, true);
  }
  attachStep();
  panels_.backend = gpuStep_ ? 1 : 0;
  panels_.energy = int(session_.model().energyType);
  panels_.weights = int(session_.model().weightType);
  if (script_) session_.solver().poll(true);
  const vk::Extent2D extent = presenter_->extent();
  camera_.width = extent.width;
  camera_.height = extent.height;
  initImGui();
  homeView();
  profile_.mesh = session_.meshPath().string();
  profile_.backend = session_.localStep().name();
  profile_.device = presenter_->context().deviceName();
  profile_.iterationsPerFrame = options_.iterationsPerFrame;
  profile_.width = extent.width;
  profile_.height = extent.height;
  return {};
}

arap::Result<std::unique_ptr<arap::LocalStep>> EditorApp::makeLocalStep(
    const arap::ArapModel& model, const std::string& backend) {
  gpuStep_ = nullptr;
  // `auto` as the command-line tools have it (engine/gpu/backend_policy.hpp).
  const std::string refusal =
      backend == "auto" ? gpu::autoBackendRefusal(presenter_->context()) : std::string();
  if (!refusal.empty())
    std::fprintf(stderr, "edit: backend auto: %s; using the CPU local step\n", refusal.c_str());
  if (backend == "gpu" || (backend == "auto" && refusal.empty())) {
    // Borrowing the drawn mesh's triangles and face lists (made before the session's step,
    // from the same mesh), instead of uploading them a second time.
    auto gpu = GpuLocalStep::create(presenter_->context(), model,
                                    renderMesh_ ? &renderMesh_->deviceMesh() : nullptr);
    if (gpu) {
      gpuStep_ = gpu.value().get();
      return std::unique_ptr<arap::LocalStep>(std::move(gpu.value()));
    }
    if (backend == "gpu") return gpu.error();
    std::fprintf(stderr, "edit: GPU local step unavailable (%s); using the CPU\n",
                 gpu.error().message.c_str());
  }
  return arap::makeCpuLocalStep(model);
}

void EditorApp::detachStep() {
  presenter_->context().device().waitIdle();
  distortionStep_.reset();
}

void EditorApp::attachStep() {
  poseDirty_ = flagsDirty_ = true;
  profile_.backend = session_.localStep().name();
}

arap::Result<void> EditorApp::createWindow() {
  glfw_.emplace();
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, script_ ? GLFW_FALSE : GLFW_TRUE);
  window_.reset(
      glfwCreateWindow(int(options_.width), int(options_.height), "arap edit", nullptr, nullptr));
  if (!window_) return arap::makeError("could not open a window");
  glfwSetWindowUserPointer(window_.get(), this);
  glfwSetKeyCallback(window_.get(), keyCallback);
  glfwSetMouseButtonCallback(window_.get(), mouseButtonCallback);
  glfwSetCursorPosCallback(window_.get(), cursorCallback);
  glfwSetScrollCallback(window_.get(), scrollCallback);
  glfwSetCharCallback(window_.get(), charCallback);
  glfwSetDropCallback(window_.get(), dropCallback);
  return {};
}

void EditorApp::initImGui() {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  imgui_.created = true;
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // layout is fixed; no imgui.ini beside the user's files
  ImGui::StyleColorsDark();
  // No GLFW backend: it would poll the OS cursor and keys, which a replay cannot drive.
  // Every event reaches ImGui through onEvent (imgui_input.hpp), a person's and a script's.
  ImGuiInput::configure(io);
  io.BackendPlatformName = "arap edit";
  io.ClipboardUserData = window_.get();
  io.SetClipboardTextFn = [](void* window, const char* text) {
    glfwSetClipboardString(static_cast<GLFWwindow*>(window), text);
  };
  io.GetClipboardTextFn = [](void* window) {
    return glfwGetClipboardString(static_cast<GLFWwindow*>(window));
  };
  loadFont();
  presenter_->initImGui();
}

bool EditorApp::vsync() const {
  if (options_.present.empty()) return !script_;
  return options_.present == "fifo";
}

// --- ToolHost -----------------------------------------------------------------------------

void EditorApp::homeView() {
  const vk::Extent2D extent = presenter_->extent();
  camera_ = render::homeView(renderMesh_->restBounds(), extent.width, extent.height);
  // The home view looks down −z: for a planar model, its top view, without perspective.
  camera_.orthographic = planar();
}

void EditorApp::stateChanged() {
  session_.stateChanged();
  flagsDirty_ = true;
}

void EditorApp::commit(const std::string& name, const EditState& before,
                       const arap::Positions& poseBefore) {
  session_.commit(name, before, poseBefore);
  flagsDirty_ = true;
}

void EditorApp::undo() {
  const EditCommand* c = session_.undo();
  if (!c) return setStatus("nothing to undo");
  setStatus("undid: " + c->name);
  flagsDirty_ = poseDirty_ = true;
}

void EditorApp::redo() {
  const EditCommand* c = session_.redo();
  if (!c) return setStatus("nothing to redo");
  setStatus("redid: " + c->name);
  flagsDirty_ = poseDirty_ = true;
}

void EditorApp::resetConstraints() {
  session_.resetConstraints();
  flagsDirty_ = poseDirty_ = true;
  setStatus("constraints and pose reset (Ctrl+Z brings the constraints back)");
}

arap::Result<void> runEditor(const EditorOptions& options) {
  try {
    EditorApp app(options);
    if (auto r = app.init(); !r) return r;
    return app.run();
  } catch (const std::exception& e) {
    return arap::makeError(std::string("edit: ") + e.what());
  }
}

}  // namespace engine::ui

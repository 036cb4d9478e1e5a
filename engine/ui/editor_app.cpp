#include "engine/ui/editor_app.hpp"

#include <cstdio>
#include <stdexcept>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/trace.hpp"

namespace engine::ui {

namespace {

std::string lowerExtension(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

GlfwSession::GlfwSession() {
  if (!glfwInit()) throw std::runtime_error("GLFW could not start (is DISPLAY set?)");
}
GlfwSession::~GlfwSession() {
  glfwTerminate();
}
void WindowDeleter::operator()(GLFWwindow* window) const {
  glfwDestroyWindow(window);
}
ImGuiSession::~ImGuiSession() {
  if (vulkan) ImGui_ImplVulkan_Shutdown();
  if (glfw) ImGui_ImplGlfw_Shutdown();
  if (context) ImGui::DestroyContext();
}

EditorApp::EditorApp(const EditorOptions& options) : options_(options) {}

EditorApp::~EditorApp() {
  if (context_) context_->device().waitIdle();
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
  if (auto r = loadInput(); !r) return r;
  if (auto r = createWindowAndDevice(); !r) return r;
  renderMesh_ = std::make_unique<render::RenderMesh>(*renderer_, model_->rest);
  panels_.backend = options_.backend == "gpu" ? 1 : 0;
  if (auto r = makeSolver(options_.backend); !r) return r;
  solver_->setConstraints(toConstraints(state_, model_->rest.vertexCount()));
  if (script_) solver_->poll(true);
  recreateSwapchain();
  initImGui();
  homeView();
  profile_.backend = local_->name();
  profile_.device = context_->deviceName();
  profile_.iterationsPerFrame = options_.iterationsPerFrame;
  return {};
}

arap::Result<void> EditorApp::loadInput() {
  arap::trace::Scope scope("load", "load");
  arap::Mesh mesh;
  arap::EnergyType energy = arap::EnergyType::Spokes;
  arap::WeightType weights = arap::WeightType::Cotan;
  std::optional<arap::Constraints> constraints;
  if (options_.input.empty()) {
    mesh = arap::makeTube();
    meshPath_ = "tube.obj";
  } else if (lowerExtension(options_.input) == ".json") {
    auto scenario = arap::loadScenario(options_.input);
    if (!scenario) return scenario.error();
    auto path = arap::resolveMeshPath(*scenario, options_.input, options_.meshRoot);
    if (!path) return path.error();
    auto read = arap::readMesh(*path);
    if (!read) return read.error();
    mesh = std::move(read.value());
    if (auto v = scenario->constraints.validate(mesh.vertexCount()); !v) return v.error();
    energy = scenario->energy;
    weights = scenario->weights;
    constraints = scenario->constraints;
    meshPath_ = std::filesystem::absolute(*path);
  } else {
    auto read = arap::readMesh(options_.input);
    if (!read) return read.error();
    mesh = std::move(read.value());
    meshPath_ = std::filesystem::absolute(options_.input);
  }
  profile_.mesh = meshPath_.string();
  panels_.energy = int(energy);
  panels_.weights = int(weights);
  model_ = std::make_unique<arap::ArapModel>(arap::buildModel(std::move(mesh), weights, energy));
  if (constraints) state_ = fromConstraints(*constraints, model_->rest.vertexCount());
  return {};
}

arap::Result<void> EditorApp::createWindowAndDevice() {
  glfw_.emplace();
  if (!glfwVulkanSupported()) return arap::makeError("GLFW finds no Vulkan loader");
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

  gpu::ContextOptions options;
  options.validation = options_.validation;
  std::uint32_t count = 0;
  const char** extensions = glfwGetRequiredInstanceExtensions(&count);
  for (std::uint32_t i = 0; i < count; ++i) options.instanceExtensions.emplace_back(extensions[i]);
  options.deviceExtensions.emplace_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  auto context = gpu::Context::create(options);
  if (!context) return context.error();
  context_ = std::move(context.value());

  VkSurfaceKHR surface = VK_NULL_HANDLE;
  if (glfwCreateWindowSurface(*context_->instance(), window_.get(), nullptr, &surface) !=
      VK_SUCCESS)
    return arap::makeError("could not create a Vulkan surface for the window");
  surface_ = vk::raii::SurfaceKHR(context_->instance(), surface);
  if (!context_->physicalDevice().getSurfaceSupportKHR(context_->queueFamily(), *surface_))
    return arap::makeError(context_->deviceName() + " cannot present to this window");
  surfaceFormat_ = chooseSurfaceFormat(context_->physicalDevice(), *surface_);

  render::RendererOptions ro;
  ro.outputFormat = surfaceFormat_.format;
  ro.outputLayout = vk::ImageLayout::ePresentSrcKHR;
  ro.framesInFlight = 1;
  renderer_ = std::make_unique<render::Renderer>(*context_, ro);

  const auto& device = context_->device();
  commandPool_ = vk::raii::CommandPool(
      device, {vk::CommandPoolCreateFlagBits::eResetCommandBuffer, context_->queueFamily()});
  commandBuffer_ = std::move(
      vk::raii::CommandBuffers(device, {*commandPool_, vk::CommandBufferLevel::ePrimary, 1})[0]);
  imageAvailable_ = vk::raii::Semaphore(device, vk::SemaphoreCreateInfo{});
  inFlight_ = vk::raii::Fence(device, {vk::FenceCreateFlagBits::eSignaled});
  return {};
}

arap::Result<void> EditorApp::makeSolver(const std::string& backend) {
  solver_.reset();
  gpuStep_ = nullptr;
  local_.reset();
  if (backend == "gpu" || backend == "auto") {
    auto gpu = GpuLocalStep::create(*context_, *model_);
    if (gpu) {
      gpuStep_ = gpu.value().get();
      local_ = std::move(gpu.value());
    } else if (backend == "gpu") {
      return gpu.error();
    } else {
      std::fprintf(stderr, "edit: GPU local step unavailable (%s); using the CPU\n",
                   gpu.error().message.c_str());
    }
  }
  if (!local_) local_ = arap::makeCpuLocalStep(*model_);
  solver_ = std::make_unique<SolverDriver>(*model_, *local_);
  poseDirty_ = true;
  return {};
}

void EditorApp::initImGui() {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  imgui_.context = true;
  ImGui::GetIO().IniFilename = nullptr;  // layout is fixed; no imgui.ini beside the user's files
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForVulkan(window_.get(), false);
  imgui_.glfw = true;

  const std::array sizes = {vk::DescriptorPoolSize{vk::DescriptorType::eCombinedImageSampler, 16}};
  imguiPool_ = vk::raii::DescriptorPool(
      context_->device(), vk::DescriptorPoolCreateInfo{
                              vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 16, sizes});
  ImGui_ImplVulkan_InitInfo info{};
  info.Instance = *context_->instance();
  info.PhysicalDevice = *context_->physicalDevice();
  info.Device = *context_->device();
  info.QueueFamily = context_->queueFamily();
  info.Queue = *context_->queue();
  info.DescriptorPool = *imguiPool_;
  info.MinImageCount = 2;
  info.ImageCount = std::max(2u, swapchain_->imageCount());
  info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  ImGui_ImplVulkan_Init(&info, renderer_->finalRenderPass());
  imgui_.vulkan = true;
  context_->submitAndWait(
      [](const vk::raii::CommandBuffer& cmd) { ImGui_ImplVulkan_CreateFontsTexture(*cmd); });
  ImGui_ImplVulkan_DestroyFontUploadObjects();
}

bool EditorApp::vsync() const {
  if (options_.present.empty()) return !script_;
  return options_.present == "fifo";
}

void EditorApp::recreateSwapchain() {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_.get(), &w, &h);
  while ((w == 0 || h == 0) && !glfwWindowShouldClose(window_.get())) {
    glfwWaitEvents();
    glfwGetFramebufferSize(window_.get(), &w, &h);
  }
  context_->device().waitIdle();
  auto next = std::make_unique<Swapchain>(*context_, *renderer_, *surface_, surfaceFormat_,
                                          vk::Extent2D{std::uint32_t(w), std::uint32_t(h)}, vsync(),
                                          swapchain_.get());
  swapchain_ = std::move(next);
  camera_.width = swapchain_->extent().width;
  camera_.height = swapchain_->extent().height;
  readback_.reset();
}

// --- ToolHost -----------------------------------------------------------------------------

void EditorApp::homeView() {
  camera_ = render::homeView(renderMesh_->restBounds(), swapchain_->extent().width,
                             swapchain_->extent().height);
}

void EditorApp::stateChanged() {
  solver_->setConstraints(toConstraints(state_, model_->rest.vertexCount()));
  flagsDirty_ = true;
}

void EditorApp::commit(const std::string& name, const EditState& before,
                       const arap::Positions& poseBefore) {
  undo_.push({name, before, state_, poseBefore, solver_->positions()});
  stateChanged();
}

void EditorApp::undo() {
  const EditCommand* c = undo_.undo();
  if (!c) return;
  state_ = c->before;
  stateChanged();
  solver_->restorePose(c->poseBefore);
  poseDirty_ = true;
}

void EditorApp::redo() {
  const EditCommand* c = undo_.redo();
  if (!c) return;
  state_ = c->after;
  stateChanged();
  solver_->restorePose(c->poseAfter);
  poseDirty_ = true;
}

void EditorApp::resetConstraints() {
  const EditState before = state_;
  state_ = {};
  if (!(state_ == before)) commit("reset constraints", before, solver_->positions());
  solver_->resetPose();
  poseDirty_ = true;
}

arap::Result<void> EditorApp::saveMesh(const std::filesystem::path& path) {
  return arap::writeMesh(path, arap::Mesh{solver_->positions(), model_->rest.triangles});
}

arap::Result<void> EditorApp::saveScenario(const std::filesystem::path& path, bool markSaved) {
  arap::Scenario s;
  s.name = path.stem().string();
  s.mesh = meshPath_.string();
  s.energy = model_->energyType;
  s.weights = model_->weightType;
  s.constraints = toConstraints(state_, model_->rest.vertexCount());
  if (meshPath_ == "tube.obj") {
    // The built-in tube has no file: write it beside the scenario so `arap deform` finds it.
    const auto meshFile = path.parent_path() / (s.name + "_mesh.obj");
    if (auto w = arap::writeMesh(meshFile, model_->rest); !w) return w;
    s.mesh = meshFile.filename().string();
  }
  auto w = arap::writeFileAtomically(path, arap::toJson(s));
  if (w && markSaved) undo_.markSaved();
  return w;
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

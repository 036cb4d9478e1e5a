// The editor's frame loop: input (live or replayed), solver, panels, render and present.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include "arap/mesh_io.hpp"
#include "arap/trace.hpp"
#include "engine/render/png.hpp"
#include "engine/ui/editor_app.hpp"

namespace engine::ui {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

arap::Result<void> EditorApp::run() {
  auto last = Clock::now();
  autosavePath_ = std::filesystem::temp_directory_path() / "arap-edit-autosave.json";
  lastAutosave_ = Clock::now();
  while (!quit_) {
    if (glfwWindowShouldClose(window_.get())) {
      if (script_ || quitConfirmed_ || !undo_.dirty()) break;
      glfwSetWindowShouldClose(window_.get(), GLFW_FALSE);
      quitDialog_ = true;
    }
    const bool rendered = frame();
    const auto now = Clock::now();
    if (rendered && !profile_.frames.empty())
      profile_.frames.back().wallMs = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    if (script_ && nextEvent_ >= script_->events.size()) quit_ = true;
  }
  context_->device().waitIdle();
  if (!options_.record.empty()) {
    InputEvent end;
    end.type = EventType::Quit;
    end.frame = frame_;
    recorded_.events.push_back(end);
  }
  if (!options_.record.empty())
    if (auto w = arap::writeFileAtomically(options_.record, toJson(recorded_)); !w) return w;
  if (!options_.profile.empty())
    if (auto w = profile_.write(options_.profile); !w) return w;
  if (options_.validation && context_->validationMessages() > 0)
    return arap::makeError(std::to_string(context_->validationMessages()) +
                           " Vulkan validation messages (printed above)");
  return {};
}

void EditorApp::dispatch(const InputEvent& e) {
  GLFWwindow* w = window_.get();
  dispatching_ = true;
  switch (e.type) {
    case EventType::Key:
      keyCallback(w, e.key, 0, e.action, e.mods);
      break;
    case EventType::MouseMove:
      cursorCallback(w, e.x, e.y);
      break;
    case EventType::MouseButton:
      mouseButtonCallback(w, e.button, e.action, e.mods);
      break;
    case EventType::Scroll:
      scrollCallback(w, e.x, e.y);
      break;
    case EventType::Screenshot:
      screenshotPath_ = e.path;
      break;
    case EventType::SaveMesh:
      if (auto r = saveMesh(e.path); !r) std::fprintf(stderr, "%s\n", r.error().message.c_str());
      break;
    case EventType::SaveScenario:
      if (auto r = saveScenario(e.path); !r)
        std::fprintf(stderr, "%s\n", r.error().message.c_str());
      break;
    case EventType::Converge:
      solver_->poll(true);
      lastStep_ = solver_->step(e.iterations, e.tolerance);
      poseDirty_ = true;
      break;
    case EventType::Quit:
      quit_ = true;
      break;
  }
  dispatching_ = false;
}

void EditorApp::updateFlags() {
  using render::VertexFlag;
  const std::size_t n = model_->rest.vertexCount();
  std::vector<VertexFlag> flags(n, VertexFlag::Free);
  if (state_.region.size() == n)
    for (std::size_t v = 0; v < n; ++v)
      flags[v] = state_.region[v] ? VertexFlag::Region : VertexFlag::Fixed;
  for (const auto& h : state_.handles)
    for (auto v : h.vertices) flags[v] = VertexFlag::Handle;
  renderMesh_->setFlags(flags);
  flagsDirty_ = false;
}

bool EditorApp::frame() {
  arap::trace::Scope frameScope("frame", "frame");
  const auto& device = context_->device();
  // One frame in flight: the mesh buffers are written by the host below.
  {
    arap::trace::Scope scope("wait for the GPU", "frame");
    if (device.waitForFences({*inFlight_}, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
      throw std::runtime_error("waiting for the frame fence failed");
  }
  FrameSample sample;
  sample.frame = frame_;
  if (submitted_) {
    const render::PassTimes t = renderer_->collectTimings(0);
    if (!profile_.frames.empty()) {
      auto& prev = profile_.frames.back();
      prev.normalsMs = t.normals;
      prev.sceneMs = t.scene;
      prev.ssaoMs = t.ssao;
      prev.blurMs = t.blur;
      prev.compositeMs = t.composite;
    }
  }

  glfwPollEvents();
  if (script_) {
    while (nextEvent_ < script_->events.size() && script_->events[nextEvent_].frame <= frame_)
      dispatch(script_->events[nextEvent_++]);
    // Deterministic replay: a pending factorisation is installed before this frame solves.
    solver_->poll(true);
  } else {
    solver_->poll(false);
  }
  if (quit_) return false;

  // Replay advances held keys by a fixed 1/60 s a frame so that its camera is reproducible.
  const auto now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - lastFrameStart_).count();
  lastFrameStart_ = now;
  tools_.update(script_ ? 1.0 / 60.0 : std::min(seconds, 0.1));

  std::optional<arap::trace::Scope> solveScope(std::in_place, "solve", "solve");
  const StepStats step = solver_->step(options_.iterationsPerFrame, tolerance_);
  solveScope.reset();
  if (step.iterations > 0) {
    lastStep_ = step;
    poseDirty_ = true;
  }
  sample.localMs = step.localMs;
  sample.solveMs = step.solveMs;
  sample.iterations = step.iterations;
  sample.energy = step.energy;
  if (step.iterations > 0) {
    energyHistory_.push_back(float(step.energy));
    if (energyHistory_.size() > 240) energyHistory_.erase(energyHistory_.begin());
  }

  std::optional<arap::trace::Scope> uploadScope(std::in_place, "upload", "frame");
  const auto upload = Clock::now();
  if (flagsDirty_) updateFlags();
  if (poseDirty_) {
    // Published from the CPU pose on this thread whichever step runs: the GPU step never
    // writes the positions drawn.
    renderMesh_->setPositions(solver_->positions());
    poseDirty_ = false;
  }
  sample.uploadMs = msSince(upload);
  uploadScope.reset();

  std::optional<arap::trace::Scope> panelScope(std::in_place, "panels", "frame");
  ImGui_ImplVulkan_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  if (panels_.visible) drawPanels();
  if (quitDialog_) drawQuitDialog();
  drawOverlay();
  ImGui::Render();
  panelScope.reset();

  renderFrame();
  if (!script_) autosave();
  profile_.frames.push_back(sample);
  if (!frameHistory_.empty() || profile_.frames.size() > 1) {
    frameHistory_.push_back(float(
        profile_.frames.size() > 1 ? profile_.frames[profile_.frames.size() - 2].wallMs : 0.0));
    if (frameHistory_.size() > 240) frameHistory_.erase(frameHistory_.begin());
  }
  ++frame_;
  return true;
}

void EditorApp::autosave() {
  if (undo_.position() == autosavedAt_ || Clock::now() - lastAutosave_ < std::chrono::seconds(5))
    return;
  if (auto w = saveScenario(autosavePath_, false); !w)
    std::fprintf(stderr, "autosave: %s\n", w.error().message.c_str());
  autosavedAt_ = undo_.position();
  lastAutosave_ = Clock::now();
}

void EditorApp::renderFrame() {
  const auto& device = context_->device();
  std::uint32_t index = 0;
  try {
    auto [result, i] = swapchain_->raii().acquireNextImage(UINT64_MAX, *imageAvailable_);
    index = i;
  } catch (const vk::OutOfDateKHRError&) {
    recreateSwapchain();
    return;
  }
  device.resetFences({*inFlight_});
  settings_.camera = camera_;
  settings_.camera.width = swapchain_->extent().width;
  settings_.camera.height = swapchain_->extent().height;
  settings_.ssao = panels_.ssao;
  const bool atRest =
      restTracker_.atRest(settings_.camera, solver_->positions(), tools_.dragging());
  settings_.interactive = panels_.lightWhileDragging && !atRest;

  const auto& cmd = commandBuffer_;
  cmd.reset();
  cmd.begin({vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  renderer_->record(cmd, *renderMesh_, settings_, swapchain_->target(index), 0,
                    [](const vk::raii::CommandBuffer& c) {
                      ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), *c);
                    });
  const bool screenshot = !screenshotPath_.empty();
  const vk::Extent2D extent = swapchain_->extent();
  if (screenshot) {
    const vk::DeviceSize bytes = vk::DeviceSize(extent.width) * extent.height * 4;
    if (!readback_)
      readback_.emplace(*context_, bytes, vk::BufferUsageFlagBits::eTransferDst,
                        gpu::MemoryIntent::Readback);
    const vk::ImageSubresourceRange range{vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1};
    vk::ImageMemoryBarrier toCopy{vk::AccessFlagBits::eColorAttachmentWrite,
                                  vk::AccessFlagBits::eTransferRead,
                                  vk::ImageLayout::ePresentSrcKHR,
                                  vk::ImageLayout::eTransferSrcOptimal,
                                  VK_QUEUE_FAMILY_IGNORED,
                                  VK_QUEUE_FAMILY_IGNORED,
                                  swapchain_->image(index),
                                  range};
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eColorAttachmentOutput,
                        vk::PipelineStageFlagBits::eTransfer, {}, {}, {}, toCopy);
    const vk::BufferImageCopy region{0,         0,
                                     0,         {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                     {0, 0, 0}, {extent.width, extent.height, 1}};
    cmd.copyImageToBuffer(swapchain_->image(index), vk::ImageLayout::eTransferSrcOptimal,
                          readback_->handle(), region);
    vk::ImageMemoryBarrier toPresent{vk::AccessFlagBits::eTransferRead,
                                     {},
                                     vk::ImageLayout::eTransferSrcOptimal,
                                     vk::ImageLayout::ePresentSrcKHR,
                                     VK_QUEUE_FAMILY_IGNORED,
                                     VK_QUEUE_FAMILY_IGNORED,
                                     swapchain_->image(index),
                                     range};
    const vk::MemoryBarrier toHost{vk::AccessFlagBits::eTransferWrite,
                                   vk::AccessFlagBits::eHostRead};
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eTransfer,
                        vk::PipelineStageFlagBits::eBottomOfPipe | vk::PipelineStageFlagBits::eHost,
                        {}, toHost, {}, toPresent);
  }
  cmd.end();

  const vk::PipelineStageFlags waitStage = vk::PipelineStageFlagBits::eColorAttachmentOutput;
  const vk::Semaphore finished = swapchain_->renderFinished(index);
  const vk::CommandBuffer raw = *cmd;
  const vk::SubmitInfo submit{*imageAvailable_, waitStage, raw, finished};
  bool outOfDate = false;
  {
    arap::trace::Scope scope("submit and present", "frame");
    std::lock_guard lock(context_->queueMutex());
    context_->queue().submit(submit, *inFlight_);
    submitted_ = true;
    try {
      const vk::SwapchainKHR chain = swapchain_->handle();
      const auto r = context_->queue().presentKHR({finished, chain, index});
      outOfDate = r == vk::Result::eSuboptimalKHR;
    } catch (const vk::OutOfDateKHRError&) {
      outOfDate = true;
    }
  }
  if (screenshot) {
    if (device.waitForFences({*inFlight_}, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
      throw std::runtime_error("waiting for the screenshot failed");
    render::RgbaImage image{extent.width, extent.height, {}};
    image.pixels.resize(std::size_t(extent.width) * extent.height * 4);
    readback_->download(*context_, image.pixels.data(), image.pixels.size());
    const bool bgra = swapchain_->format() == vk::Format::eB8G8R8A8Srgb ||
                      swapchain_->format() == vk::Format::eB8G8R8A8Unorm;
    for (std::size_t p = 0; p < image.pixels.size(); p += 4) {
      if (bgra) std::swap(image.pixels[p], image.pixels[p + 2]);
      image.pixels[p + 3] = 255;
    }
    if (auto w = render::writePng(screenshotPath_, image); !w)
      std::fprintf(stderr, "%s\n", w.error().message.c_str());
    screenshotPath_.clear();
  }
  if (outOfDate) recreateSwapchain();
}

}  // namespace engine::ui

#pragma once
// The editor's Vulkan side and nothing else: instance and device for a window, its surface and
// swapchain, the renderer, one frame in flight (command buffer, fence, semaphore), screenshot
// readback, and Dear ImGui's Vulkan backend. It draws whatever mesh and overlay it is given;
// the edit lives in EditSession.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>

#include <vulkan/vulkan_raii.hpp>

#include "arap/result.hpp"
#include "engine/gpu/buffer.hpp"
#include "engine/gpu/context.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/renderer.hpp"
#include "engine/ui/swapchain.hpp"

struct GLFWwindow;

namespace engine::ui {

struct PresenterOptions {
  bool validation = false;  // Vulkan validation layer
  bool vsync = true;        // FIFO, else MAILBOX
};

class Presenter {
 public:
  /// Fails (with a message) when there is no Vulkan loader, device or surface for `window`.
  static arap::Result<std::unique_ptr<Presenter>> create(GLFWwindow* window,
                                                         const PresenterOptions& options);
  ~Presenter();
  Presenter(const Presenter&) = delete;
  Presenter& operator=(const Presenter&) = delete;

  gpu::Context& context() { return *context_; }
  render::Renderer& renderer() { return *renderer_; }
  vk::Extent2D extent() const { return swapchain_->extent(); }

  /// Waits for the frame in flight; its pass timings when one was submitted since last time.
  std::optional<render::PassTimes> waitForFrame();
  /// Records, submits and presents a frame; with a `screenshot` path, waits for it and writes
  /// the picture there as PNG. A swapchain out of date is made again (the frame is dropped).
  arap::Result<void> present(const render::RenderMesh& mesh, render::FrameSettings settings,
                             const render::OverlayRecorder& overlay,
                             const std::filesystem::path& screenshot);
  /// A swapchain for the window's framebuffer size (waits while the window is minimised).
  void recreateSwapchain();

  /// ImGui's Vulkan backend on the renderer's final pass, fonts uploaded (call after the
  /// ImGui context exists and its fonts are added); shut down by the destructor.
  void initImGui();

 private:
  Presenter(GLFWwindow* window, const PresenterOptions& options);

  GLFWwindow* window_;
  PresenterOptions options_;
  // Declared in creation order and destroyed in reverse: everything before the device, the
  // surface before the instance.
  std::unique_ptr<gpu::Context> context_;
  vk::raii::SurfaceKHR surface_ = nullptr;
  vk::SurfaceFormatKHR surfaceFormat_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<Swapchain> swapchain_;
  vk::raii::CommandPool commandPool_ = nullptr;
  vk::raii::CommandBuffer commandBuffer_ = nullptr;
  vk::raii::Semaphore imageAvailable_ = nullptr;
  vk::raii::Fence inFlight_ = nullptr;
  std::optional<gpu::Buffer> readback_;
  vk::raii::DescriptorPool imguiPool_ = nullptr;
  bool imgui_ = false;
  bool submitted_ = false;  // a frame is in flight (or finished) whose timings are unread
};

}  // namespace engine::ui

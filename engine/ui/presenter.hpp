#pragma once
// The editor's Vulkan side and nothing else: instance and device for a window, its surface and
// swapchain, the renderer, a ring of frames in flight (command buffer, fence, semaphore each),
// screenshot readback, and Dear ImGui's Vulkan backend. It draws whatever mesh and overlay it is
// given; the edit lives in EditSession.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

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

  /// Frames that may be in flight at once; as many as a device mesh's positions ring
  /// (gpu::kPositionBuffers), so that publishing after waitForFrame never rewrites a buffer a
  /// frame in flight reads.
  static constexpr std::uint32_t kFramesInFlight = 2;

  /// Waits for the fence of the frame slot about to be recorded (the frame recorded
  /// kFramesInFlight frames ago), so that host writes it read may be made again; that frame's
  /// pass timings when it was submitted and not yet read.
  std::optional<render::PassTimes> waitForFrame();
  /// The slot the next frame is recorded in (waitForFrame waits for its last use).
  std::uint32_t frameSlot() const { return slot_; }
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
  /// One frame slot: what a frame in flight holds until its fence signals.
  struct FrameSlot {
    vk::raii::CommandBuffer commands = nullptr;
    vk::raii::Semaphore imageAvailable = nullptr;
    vk::raii::Fence done = nullptr;
    bool submitted = false;  // in flight (or finished) with timings unread
  };
  std::vector<FrameSlot> slots_;  // kFramesInFlight, freed before their pool
  std::uint32_t slot_ = 0;        // the slot the next frame is recorded in
  std::optional<gpu::Buffer> readback_;
  vk::raii::DescriptorPool imguiPool_ = nullptr;
  bool imgui_ = false;
};

}  // namespace engine::ui

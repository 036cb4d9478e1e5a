#pragma once
// The mesh renderer. One frame is four kinds of pass, recorded into the caller's command buffer:
//   1. normals (compute): per-vertex normals of the positions being drawn;
//   2. scene (MSAA): the shaded mesh, its view normals and depth, and the wireframes (of the
//      mesh as drawn, of the rest pose);
//   3. SSAO at half resolution, then a two-pass depth-aware blur;
//   4. final: background, colour × AO, then the caller's overlay (Dear ImGui) in the same
//      classic VkRenderPass, into any image of the output format (offscreen or swapchain).
// An interactive frame (FrameSettings::interactive) is the normals and the final pass alone:
// background (copied from an image drawn once per extent where the output allows), mesh and
// wireframes with one sample, then the overlay.
// The internal attachments follow the output's size; the output target is created apart from
// the passes so that the editor can point the final pass at each swapchain image.
#include <cstdint>
#include <functional>
#include <memory>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/context.hpp"
#include "engine/render/camera.hpp"
#include "engine/render/image.hpp"

namespace engine::render {

class RenderMesh;

/// GPU time of each pass of one frame, milliseconds.
struct PassTimes {
  double normals = 0;
  double scene = 0;  // in an interactive frame its one pass: background, mesh and overlay
  double ssao = 0;
  double blur = 0;
  double composite = 0;  // including the caller's overlay; 0 in an interactive frame
  double total() const { return normals + scene + ssao + blur + composite; }
};

struct RendererOptions {
  /// Format of the images the final pass writes. For an sRGB format the hardware encodes
  /// (cheaper on lavapipe); for a UNORM one the shader does, so both show the same picture.
  vk::Format outputFormat = vk::Format::eR8G8B8A8Srgb;
  /// Layout the final pass leaves the output in: transfer source for readback, present source
  /// (vk::ImageLayout::ePresentSrcKHR) for a swapchain.
  vk::ImageLayout outputLayout = vk::ImageLayout::eTransferSrcOptimal;
  /// Samples of the scene pass; more than one (the SSAO pass reads a multisampled target).
  vk::SampleCountFlagBits samples = vk::SampleCountFlagBits::e4;
  /// Frames that may be in flight at once: each has its own timestamp queries.
  std::uint32_t framesInFlight = 2;
  /// The normals pass reads uniform texel buffers (faster on lavapipe) where the mesh's arrays
  /// fit the device's texel views, storage buffers otherwise; false: storage buffers always.
  bool texelNormals = true;
  /// Interactive frames start from a copy of the background, drawn once per output extent,
  /// into outputs that allow it (createOutputTarget's `image`); false: they shade it each frame.
  bool cacheBackground = true;
};

struct FrameSettings {
  Camera camera;  // its width and height must match the output's extent
  bool ssao = true;
  float aoStrength = 1.0f;  // 0: no darkening, 1: full
  /// World units; 0: 8 % of the distance from the eye to the target.
  double aoRadius = 0;
  /// Draw the rest pose as a faint wireframe over the scene.
  bool showRest = false;
  /// Draw the edges of the mesh as drawn (the current pose) where the surface does not hide
  /// them.
  bool showWire = false;
  /// Debugging: show the blurred ambient occlusion term alone, in grey.
  bool showAoOnly = false;
  /// A cheaper frame for while the mesh or the view moves: one pass straight into the output,
  /// one sample instead of the MSAA scene pass, and no SSAO. The caller goes back to full frames
  /// once the mesh is at rest.
  bool interactive = false;
};

/// A framebuffer of the final pass over one image view of the output format and a depth image
/// of its own (an interactive frame draws the mesh in the final pass).
class OutputTarget {
 public:
  OutputTarget(Image depth, vk::raii::Framebuffer framebuffer, vk::Extent2D extent,
               vk::Image copyDestination)
      : depth_(std::move(depth)),
        framebuffer_(std::move(framebuffer)),
        extent_(extent),
        copyDestination_(copyDestination) {}
  vk::Framebuffer framebuffer() const { return *framebuffer_; }
  vk::Extent2D extent() const { return extent_; }
  /// The image behind the framebuffer's colour view when it may be a transfer destination,
  /// else null.
  vk::Image copyDestination() const { return copyDestination_; }

 private:
  Image depth_;  // outlives the framebuffer that names it
  vk::raii::Framebuffer framebuffer_;
  vk::Extent2D extent_;
  vk::Image copyDestination_;
};

using OverlayRecorder = std::function<void(const vk::raii::CommandBuffer&)>;

class Renderer {
 public:
  explicit Renderer(const gpu::Context& context, const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const gpu::Context& context() const;
  const RendererOptions& options() const;

  /// The final pass: a colour attachment of outputFormat (load: don't care, final layout:
  /// outputLayout) and a depth attachment, one subpass. Hand it to ImGui_ImplVulkan_Init.
  vk::RenderPass finalRenderPass() const;
  /// A framebuffer of the final pass over `view` (an image of outputFormat, colour-attachment
  /// usage) and a depth image of `extent` made here. `image`: the image behind `view` when it
  /// was made with transfer-destination usage too; interactive frames then copy the cached
  /// background into it instead of shading it.
  OutputTarget createOutputTarget(vk::ImageView view, vk::Extent2D extent,
                                  vk::Image image = {}) const;

  /// Records one frame into `cmd` (outside any render pass): normals, scene, SSAO, blur and the
  /// final pass into `output`, with `overlay` recorded inside the final pass after the
  /// composite. Positions drawn: the mesh's device mesh (RenderMesh::setPositions); writes to
  /// it by compute or transfer earlier in the same queue are made visible here. When the output's
  /// size differs from the last frame's, the internal attachments are recreated (after waiting for
  /// the device to go idle).
  void record(const vk::raii::CommandBuffer& cmd, const RenderMesh& mesh,
              const FrameSettings& settings, const OutputTarget& output,
              std::uint32_t frameSlot = 0, const OverlayRecorder& overlay = {});

  /// Reads the timestamps of the frame last recorded with `frameSlot`; call once its
  /// submission has finished. Also stored as lastPassTimes().
  PassTimes collectTimings(std::uint32_t frameSlot = 0);
  const PassTimes& lastPassTimes() const;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace engine::render

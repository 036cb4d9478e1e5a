#pragma once
// Headless output: an RGBA8 image the final pass renders into, and its readback.
#include <cstdint>
#include <optional>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/buffer.hpp"
#include "engine/render/image.hpp"
#include "engine/render/png.hpp"
#include "engine/render/renderer.hpp"

namespace engine::render {

class RenderMesh;

class OffscreenTarget {
 public:
  /// The renderer's output format must be R8G8B8A8 (UNORM or sRGB) and its output layout
  /// transfer-source (the RendererOptions defaults).
  OffscreenTarget(const Renderer& renderer, std::uint32_t width, std::uint32_t height);

  const OutputTarget& output() const { return *output_; }
  vk::Extent2D extent() const { return image_.desc().extent; }
  /// Records the copy of the rendered image into the readback buffer; after Renderer::record.
  void recordReadback(const vk::raii::CommandBuffer& cmd) const;
  /// The pixels copied by the last readback, once its submission has finished.
  RgbaImage pixels() const;

 private:
  const gpu::Context& context_;
  Image image_;
  std::optional<OutputTarget> output_;
  gpu::Buffer readback_;
};

/// One headless frame: records, submits, waits and reads back. The pass times are then in
/// renderer.lastPassTimes().
RgbaImage renderToImage(Renderer& renderer, const RenderMesh& mesh, const FrameSettings& settings,
                        OffscreenTarget& target);

}  // namespace engine::render

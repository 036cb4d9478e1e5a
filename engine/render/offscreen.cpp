#include "engine/render/offscreen.hpp"

#include <cassert>
#include <cstring>

namespace engine::render {

OffscreenTarget::OffscreenTarget(const Renderer& renderer, std::uint32_t width,
                                 std::uint32_t height)
    : context_(renderer.context()),
      image_(context_,
             {vk::Extent2D(width, height), renderer.options().outputFormat,
              vk::ImageUsageFlagBits::eColorAttachment | vk::ImageUsageFlagBits::eTransferSrc |
                  vk::ImageUsageFlagBits::eTransferDst}),
      readback_(context_, vk::DeviceSize(width) * height * 4, vk::BufferUsageFlagBits::eTransferDst,
                gpu::MemoryIntent::Readback) {
  assert(renderer.options().outputFormat == vk::Format::eR8G8B8A8Unorm ||
         renderer.options().outputFormat == vk::Format::eR8G8B8A8Srgb);
  assert(renderer.options().outputLayout == vk::ImageLayout::eTransferSrcOptimal);
  output_.emplace(renderer.createOutputTarget(image_.view(), extent(), image_.image()));
}

void OffscreenTarget::recordReadback(const vk::raii::CommandBuffer& cmd) const {
  const vk::BufferImageCopy region(
      0, 0, 0, vk::ImageSubresourceLayers(vk::ImageAspectFlagBits::eColor, 0, 0, 1), {0, 0, 0},
      vk::Extent3D(extent(), 1));
  cmd.copyImageToBuffer(image_.image(), vk::ImageLayout::eTransferSrcOptimal, readback_.handle(),
                        region);
  const vk::MemoryBarrier toHost(vk::AccessFlagBits::eTransferWrite, vk::AccessFlagBits::eHostRead);
  cmd.pipelineBarrier(vk::PipelineStageFlagBits::eTransfer, vk::PipelineStageFlagBits::eHost, {},
                      toHost, {}, {});
}

RgbaImage OffscreenTarget::pixels() const {
  RgbaImage out{extent().width, extent().height, {}};
  out.pixels.resize(std::size_t(out.width) * out.height * 4);
  readback_.download(context_, out.pixels.data(), out.pixels.size());
  return out;
}

RgbaImage renderToImage(Renderer& renderer, const RenderMesh& mesh, const FrameSettings& settings,
                        OffscreenTarget& target) {
  renderer.context().submitAndWait([&](const vk::raii::CommandBuffer& cmd) {
    renderer.record(cmd, mesh, settings, target.output());
    target.recordReadback(cmd);
  });
  renderer.collectTimings();
  return target.pixels();
}

}  // namespace engine::render

#include "engine/render/image.hpp"

#include <stdexcept>

#include "engine/gpu/buffer.hpp"

namespace engine::render {

Image::Image(const gpu::Context& context, const ImageDesc& desc) : desc_(desc) {
  const auto& device = context.device();
  image_ = vk::raii::Image(device, vk::ImageCreateInfo{}
                                       .setImageType(vk::ImageType::e2D)
                                       .setFormat(desc.format)
                                       .setExtent(vk::Extent3D(desc.extent, 1))
                                       .setMipLevels(1)
                                       .setArrayLayers(1)
                                       .setSamples(desc.samples)
                                       .setTiling(vk::ImageTiling::eOptimal)
                                       .setUsage(desc.usage)
                                       .setSharingMode(vk::SharingMode::eExclusive)
                                       .setInitialLayout(vk::ImageLayout::eUndefined));
  const vk::MemoryRequirements req = image_.getMemoryRequirements();
  const auto type = gpu::findMemoryType(context.physicalDevice().getMemoryProperties(),
                                        req.memoryTypeBits, gpu::MemoryIntent::DeviceLocal);
  if (!type) throw std::runtime_error("no memory type for a render target image");
  memory_ = vk::raii::DeviceMemory(device, vk::MemoryAllocateInfo(req.size, *type));
  image_.bindMemory(*memory_, 0);
  view_ = vk::raii::ImageView(
      device, vk::ImageViewCreateInfo{}
                  .setImage(*image_)
                  .setViewType(vk::ImageViewType::e2D)
                  .setFormat(desc.format)
                  .setSubresourceRange(vk::ImageSubresourceRange(desc.aspect, 0, 1, 0, 1)));
}

}  // namespace engine::render

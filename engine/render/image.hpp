#pragma once
// A 2D image with its own memory and one view: the renderer's attachments and its offscreen
// output.
#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/context.hpp"

namespace engine::render {

struct ImageDesc {
  vk::Extent2D extent;
  vk::Format format = vk::Format::eR8G8B8A8Unorm;
  vk::ImageUsageFlags usage;
  vk::SampleCountFlagBits samples = vk::SampleCountFlagBits::e1;
  vk::ImageAspectFlags aspect = vk::ImageAspectFlagBits::eColor;
};

class Image {
 public:
  /// Throws std::runtime_error when no memory type fits.
  Image(const gpu::Context& context, const ImageDesc& desc);

  vk::Image image() const { return *image_; }
  vk::ImageView view() const { return *view_; }
  const ImageDesc& desc() const { return desc_; }

 private:
  ImageDesc desc_;
  // Destroyed in reverse order: the view, the image, then the memory bound to it (declared
  // first so that it outlives the image, although it is allocated after it).
  vk::raii::DeviceMemory memory_ = nullptr;
  vk::raii::Image image_ = nullptr;
  vk::raii::ImageView view_ = nullptr;
};

}  // namespace engine::render

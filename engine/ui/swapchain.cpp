#include "engine/ui/swapchain.hpp"

#include <algorithm>
#include <stdexcept>

namespace engine::ui {

vk::SurfaceFormatKHR chooseSurfaceFormat(const vk::raii::PhysicalDevice& device,
                                         vk::SurfaceKHR surface) {
  const auto formats = device.getSurfaceFormatsKHR(surface);
  for (vk::Format wanted : {vk::Format::eB8G8R8A8Srgb, vk::Format::eR8G8B8A8Srgb,
                            vk::Format::eB8G8R8A8Unorm, vk::Format::eR8G8B8A8Unorm})
    for (const auto& f : formats)
      if (f.format == wanted && f.colorSpace == vk::ColorSpaceKHR::eSrgbNonlinear) return f;
  throw std::runtime_error("the window surface offers no 8-bit RGBA or BGRA format");
}

Swapchain::Swapchain(const gpu::Context& context, const render::Renderer& renderer,
                     vk::SurfaceKHR surface, vk::SurfaceFormatKHR format, vk::Extent2D wanted,
                     bool vsync, const Swapchain* previous)
    : format_(format.format) {
  const auto& physical = context.physicalDevice();
  const auto caps = physical.getSurfaceCapabilitiesKHR(surface);
  if (caps.currentExtent.width != 0xFFFFFFFFu) {
    extent_ = caps.currentExtent;
  } else {
    extent_.width = std::clamp(wanted.width, caps.minImageExtent.width, caps.maxImageExtent.width);
    extent_.height =
        std::clamp(wanted.height, caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  const auto modes = physical.getSurfacePresentModesKHR(surface);
  if (!vsync && std::find(modes.begin(), modes.end(), vk::PresentModeKHR::eMailbox) != modes.end())
    presentMode_ = vk::PresentModeKHR::eMailbox;
  std::uint32_t count = std::max(caps.minImageCount + 1, 2u);
  if (caps.maxImageCount != 0) count = std::min(count, caps.maxImageCount);

  vk::SwapchainCreateInfoKHR info;
  info.surface = surface;
  info.minImageCount = count;
  info.imageFormat = format.format;
  info.imageColorSpace = format.colorSpace;
  info.imageExtent = extent_;
  info.imageArrayLayers = 1;
  info.imageUsage = vk::ImageUsageFlagBits::eColorAttachment | vk::ImageUsageFlagBits::eTransferSrc;
  // The renderer copies its cached background into images that allow it.
  const bool copyInto = bool(caps.supportedUsageFlags & vk::ImageUsageFlagBits::eTransferDst);
  if (copyInto) info.imageUsage |= vk::ImageUsageFlagBits::eTransferDst;
  info.imageSharingMode = vk::SharingMode::eExclusive;
  info.preTransform = caps.currentTransform;
  info.compositeAlpha = vk::CompositeAlphaFlagBitsKHR::eOpaque;
  info.presentMode = presentMode_;
  info.clipped = VK_TRUE;
  info.oldSwapchain = previous ? previous->handle() : vk::SwapchainKHR{};
  swapchain_ = vk::raii::SwapchainKHR(context.device(), info);
  images_ = swapchain_.getImages();

  for (vk::Image image : images_) {
    vk::ImageViewCreateInfo viewInfo;
    viewInfo.image = image;
    viewInfo.viewType = vk::ImageViewType::e2D;
    viewInfo.format = format.format;
    viewInfo.subresourceRange = {vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1};
    views_.emplace_back(context.device(), viewInfo);
    targets_.push_back(
        renderer.createOutputTarget(*views_.back(), extent_, copyInto ? image : vk::Image{}));
    renderFinished_.emplace_back(context.device(), vk::SemaphoreCreateInfo{});
  }
}

}  // namespace engine::ui

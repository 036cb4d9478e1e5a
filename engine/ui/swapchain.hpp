#pragma once
// The window's swapchain: images of the renderer's output format, one final-pass target per
// image, and the per-image semaphores that presentation waits on.
#include <cstdint>
#include <vector>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/context.hpp"
#include "engine/render/renderer.hpp"

namespace engine::ui {

/// Surface format the editor renders to: an 8-bit BGRA or RGBA format, sRGB preferred.
vk::SurfaceFormatKHR chooseSurfaceFormat(const vk::raii::PhysicalDevice& device,
                                         vk::SurfaceKHR surface);

class Swapchain {
 public:
  /// `previous` (may be null) is retired by the new one. Images get colour-attachment and
  /// transfer-source usage (screenshots).
  Swapchain(const gpu::Context& context, const render::Renderer& renderer, vk::SurfaceKHR surface,
            vk::SurfaceFormatKHR format, vk::Extent2D wanted, bool vsync,
            const Swapchain* previous);

  vk::SwapchainKHR handle() const { return *swapchain_; }
  const vk::raii::SwapchainKHR& raii() const { return swapchain_; }
  vk::Extent2D extent() const { return extent_; }
  vk::Format format() const { return format_; }
  vk::PresentModeKHR presentMode() const { return presentMode_; }
  std::uint32_t imageCount() const { return std::uint32_t(images_.size()); }
  vk::Image image(std::uint32_t index) const { return images_[index]; }
  const render::OutputTarget& target(std::uint32_t index) const { return targets_[index]; }
  vk::Semaphore renderFinished(std::uint32_t index) const { return *renderFinished_[index]; }

 private:
  vk::Extent2D extent_;
  vk::Format format_;
  vk::PresentModeKHR presentMode_ = vk::PresentModeKHR::eFifo;
  vk::raii::SwapchainKHR swapchain_ = nullptr;
  std::vector<vk::Image> images_;  // owned by the swapchain
  // Views before the framebuffers that use them, so the framebuffers go first.
  std::vector<vk::raii::ImageView> views_;
  std::vector<render::OutputTarget> targets_;
  std::vector<vk::raii::Semaphore> renderFinished_;
};

}  // namespace engine::ui

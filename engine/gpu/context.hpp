#pragma once
// The Vulkan context: instance, chosen physical device, logical device and its one queue.
// One application context owns everything GPU-side; nothing here is global.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan_raii.hpp>

#include "arap/result.hpp"

namespace engine::gpu {

struct ContextOptions {
  /// Substring of the device name to pick; empty: $ARAP_VULKAN_DEVICE, else discrete GPU >
  /// integrated GPU > anything else (lavapipe).
  std::string deviceName;
  /// VK_LAYER_KHRONOS_validation plus a messenger that counts (and prints) every message.
  bool validation = false;
  /// Extra instance extensions (GLFW's surface extensions for the editor).
  std::vector<std::string> instanceExtensions;
  /// Extra device extensions (VK_KHR_swapchain for the editor).
  std::vector<std::string> deviceExtensions;
  /// When set, the queue family must also satisfy this (presentation support).
  std::function<bool(const vk::raii::PhysicalDevice&, std::uint32_t family)> queueFilter;
};

class Context {
 public:
  /// Fails with a clear message when there is no Vulkan loader or no usable device.
  static arap::Result<std::unique_ptr<Context>> create(const ContextOptions& options);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const vk::raii::Context& loader() const;
  const vk::raii::Instance& instance() const;
  const vk::raii::PhysicalDevice& physicalDevice() const;
  const vk::raii::Device& device() const;
  const vk::raii::Queue& queue() const;  // graphics + compute + transfer
  std::uint32_t queueFamily() const;
  std::string deviceName() const;
  bool isDiscrete() const;
  /// Nanoseconds per timestamp tick.
  double timestampPeriod() const;
  const vk::PhysicalDeviceProperties& properties() const;
  /// Core features turned on (those of fillModeNonSolid, samplerAnisotropy, wideLines and
  /// largePoints that the device has).
  const vk::PhysicalDeviceFeatures& enabledFeatures() const;

  /// Number of validation messages (warning or error) seen so far; tests require 0.
  std::uint32_t validationMessages() const;

  /// Records with `record` into a one-time command buffer, submits it and waits.
  void submitAndWait(const std::function<void(const vk::raii::CommandBuffer&)>& record) const;
  /// Submits one command buffer under queueMutex().
  void submit(vk::CommandBuffer commandBuffer, vk::Fence fence) const;
  /// Vulkan requires queue submissions to be externally synchronized: hold this around any
  /// direct use of queue() when several threads may submit.
  std::mutex& queueMutex() const;

  struct Impl;

 private:
  explicit Context(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Lists the names of the devices Vulkan offers (empty when there is no loader or device).
std::vector<std::string> listDevices();

}  // namespace engine::gpu

#pragma once
// Buffers asked for by intent rather than by memory flags.
#include <cstddef>
#include <cstring>
#include <span>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/context.hpp"

namespace engine::gpu {

enum class MemoryIntent {
  DeviceLocal,  // GPU only; filled by copies or shaders (host-visible if that is all there is)
  Upload,       // host-visible, written by the CPU every frame
  Readback,     // host-visible and cached, read by the CPU
};

class Buffer {
 public:
  Buffer(const Context& context, vk::DeviceSize size, vk::BufferUsageFlags usage,
         MemoryIntent intent);
  Buffer(Buffer&&) noexcept = default;
  Buffer& operator=(Buffer&&) noexcept = default;

  vk::Buffer handle() const { return *buffer_; }
  vk::DeviceSize size() const { return size_; }
  /// Mapped pointer for host-visible memory, nullptr otherwise.
  void* mapped() const { return mapped_; }
  bool hostVisible() const { return mapped_ != nullptr; }

  /// Writes bytes: a memcpy where host-visible, else a staging copy (submits and waits).
  void upload(const Context& context, const void* data, vk::DeviceSize bytes,
              vk::DeviceSize offset = 0);
  template <class T>
  void upload(const Context& context, std::span<const T> data) {
    upload(context, data.data(), data.size_bytes());
  }

 private:
  // Destruction order matters: the buffer goes before the memory bound to it.
  vk::raii::DeviceMemory memory_ = nullptr;
  vk::raii::Buffer buffer_ = nullptr;
  vk::DeviceSize size_ = 0;
  void* mapped_ = nullptr;
};

}  // namespace engine::gpu

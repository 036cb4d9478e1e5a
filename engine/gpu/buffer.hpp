#pragma once
// Buffers asked for by intent rather than by memory flags.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <vector>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/context.hpp"

namespace engine::gpu {

enum class MemoryIntent {
  DeviceLocal,  // GPU only; filled by copies or shaders (host-visible if that is all there is)
  Upload,       // host-visible, written by the CPU every frame
  Readback,     // host-visible and cached, read by the CPU
};

/// Auto maps host-visible memory; Staged never maps, so that every transfer goes through a
/// staging copy as on a discrete GPU (tests use it to exercise that path on any device).
enum class HostAccess { Auto, Staged };

/// The memory type for `intent` among those allowed by `typeBits` (a buffer's
/// memoryTypeBits), or nullopt when none fits. Required properties per intent:
///   DeviceLocal: none; prefers device-local without host access, then device-local at all.
///   Upload:      host-visible + host-coherent; prefers uncached.
///   Readback:    host-visible + host-coherent; prefers host-cached.
/// Among equal candidates the lowest index wins (the order the driver ranks them in).
std::optional<std::uint32_t> findMemoryType(const vk::PhysicalDeviceMemoryProperties& memory,
                                            std::uint32_t typeBits, MemoryIntent intent);

/// One buffer with its own memory allocation (no sub-allocation: the buffers here are few and
/// long-lived). Host-visible memory stays mapped for the buffer's life. DeviceLocal buffers
/// always get transfer-src/dst usage so that upload() and download() can go through staging.
class Buffer {
 public:
  /// Throws vk::SystemError when the allocation fails and std::runtime_error when no memory
  /// type fits; `size` must be > 0.
  Buffer(const Context& context, vk::DeviceSize size, vk::BufferUsageFlags usage,
         MemoryIntent intent, HostAccess access = HostAccess::Auto);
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
  /// Reads bytes: a memcpy where host-visible, else a staging copy (submits and waits).
  void download(const Context& context, void* data, vk::DeviceSize bytes,
                vk::DeviceSize offset = 0) const;

  MemoryIntent intent() const { return intent_; }
  std::uint32_t memoryType() const { return memoryType_; }

 private:
  // Destruction order matters: the buffer goes before the memory bound to it.
  vk::raii::DeviceMemory memory_ = nullptr;
  vk::raii::Buffer buffer_ = nullptr;
  vk::DeviceSize size_ = 0;
  void* mapped_ = nullptr;
  MemoryIntent intent_ = MemoryIntent::DeviceLocal;
  std::uint32_t memoryType_ = 0;
};

/// Host-written data that frames read while the host writes the next version: a ring of
/// Upload buffers, so that frames can be in flight while the CPU fills the next one (Granite's
/// rule: memory the GPU may still read is never rewritten). A frame takes the newest buffer
/// (forFrame); the next write then moves on to another buffer, and writes that no frame has
/// taken yet go into the same one. The rule for the caller: with a ring as long as the frames in
/// flight, write only after waiting for the fence of the frame about to be recorded (the
/// buffer written was then last taken by a frame at least that old).
class UploadRing {
 public:
  /// `count` buffers (at least 1) of `size` bytes each; throws as Buffer does.
  UploadRing(const Context& context, vk::DeviceSize size, vk::BufferUsageFlags usage,
             std::uint32_t count);

  /// The mapped memory of the buffer the next frame will take: the newest when no frame has
  /// taken it yet, else the next in the ring. Its old bytes are stale: write all of them.
  void* write();
  /// The newest buffer, marked as taken by the frame being recorded.
  const Buffer& forFrame();
  /// The newest buffer, without taking it (reads in tests, sizes).
  const Buffer& newest() const { return buffers_[newest_]; }
  /// Buffer `i` of the ring, in ring order.
  const Buffer& at(std::uint32_t i) const { return buffers_[i]; }
  std::uint32_t count() const { return std::uint32_t(buffers_.size()); }

 private:
  std::vector<Buffer> buffers_;
  std::uint32_t newest_ = 0;
  bool taken_ = false;  // a frame was recorded with buffers_[newest_]
};

}  // namespace engine::gpu

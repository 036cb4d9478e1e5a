#include "engine/gpu/buffer.hpp"

#include <cassert>
#include <stdexcept>

namespace engine::gpu {

namespace {

using Mem = vk::MemoryPropertyFlagBits;

// Higher is better; negative means the type does not qualify.
int score(vk::MemoryPropertyFlags flags, MemoryIntent intent) {
  const bool deviceLocal = bool(flags & Mem::eDeviceLocal);
  const bool hostVisible = bool(flags & Mem::eHostVisible);
  const bool coherent = bool(flags & Mem::eHostCoherent);
  const bool cached = bool(flags & Mem::eHostCached);
  // Lazily allocated and protected memory cannot back buffers we read or map.
  if (flags & (Mem::eLazilyAllocated | Mem::eProtected)) return -1;
  switch (intent) {
    case MemoryIntent::DeviceLocal:
      if (deviceLocal && !hostVisible) return 3;
      return deviceLocal ? 2 : 1;
    case MemoryIntent::Upload:
      if (!hostVisible || !coherent) return -1;
      // Host memory rather than a (possibly small) device-local host-visible window.
      return 1 + (cached ? 0 : 2) + (deviceLocal ? 0 : 1);
    case MemoryIntent::Readback:
      if (!hostVisible || !coherent) return -1;
      return 1 + (cached ? 2 : 0) + (deviceLocal ? 0 : 1);
  }
  return -1;
}

}  // namespace

std::optional<std::uint32_t> findMemoryType(const vk::PhysicalDeviceMemoryProperties& memory,
                                            std::uint32_t typeBits, MemoryIntent intent) {
  std::optional<std::uint32_t> best;
  int bestScore = -1;
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    if (!(typeBits & (1u << i))) continue;
    int s = score(memory.memoryTypes[i].propertyFlags, intent);
    if (s > bestScore) {
      bestScore = s;
      best = i;
    }
  }
  return best;
}

Buffer::Buffer(const Context& context, vk::DeviceSize size, vk::BufferUsageFlags usage,
               MemoryIntent intent, HostAccess access)
    : size_(size), intent_(intent) {
  if (size == 0) throw std::invalid_argument("gpu::Buffer: size must be > 0");
  if (intent == MemoryIntent::DeviceLocal || access == HostAccess::Staged)
    usage |= vk::BufferUsageFlagBits::eTransferDst | vk::BufferUsageFlagBits::eTransferSrc;
  const auto& device = context.device();
  buffer_ = vk::raii::Buffer(device, vk::BufferCreateInfo({}, size, usage));
  auto requirements = buffer_.getMemoryRequirements();
  auto type = findMemoryType(context.physicalDevice().getMemoryProperties(),
                             requirements.memoryTypeBits, intent);
  if (!type) throw std::runtime_error("gpu::Buffer: no memory type fits the request");
  memoryType_ = *type;
  memory_ = vk::raii::DeviceMemory(device, vk::MemoryAllocateInfo(requirements.size, *type));
  buffer_.bindMemory(*memory_, 0);
  auto flags = context.physicalDevice().getMemoryProperties().memoryTypes[*type].propertyFlags;
  if ((flags & Mem::eHostVisible) && access == HostAccess::Auto)
    mapped_ = memory_.mapMemory(0, VK_WHOLE_SIZE);
}

void Buffer::upload(const Context& context, const void* data, vk::DeviceSize bytes,
                    vk::DeviceSize offset) {
  if (bytes == 0) return;
  if (offset + bytes > size_) throw std::out_of_range("gpu::Buffer::upload past the end");
  if (mapped_) {
    std::memcpy(static_cast<char*>(mapped_) + offset, data, bytes);
    return;
  }
  Buffer staging(context, bytes, vk::BufferUsageFlagBits::eTransferSrc, MemoryIntent::Upload);
  std::memcpy(staging.mapped(), data, bytes);
  context.submitAndWait([&](const vk::raii::CommandBuffer& cmd) {
    cmd.copyBuffer(staging.handle(), *buffer_, vk::BufferCopy(0, offset, bytes));
    // Later submissions on the queue (any stage) see the copy.
    vk::MemoryBarrier barrier(vk::AccessFlagBits::eTransferWrite,
                              vk::AccessFlagBits::eMemoryRead | vk::AccessFlagBits::eMemoryWrite);
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eTransfer,
                        vk::PipelineStageFlagBits::eAllCommands, {}, barrier, {}, {});
  });
}

void Buffer::download(const Context& context, void* data, vk::DeviceSize bytes,
                      vk::DeviceSize offset) const {
  if (bytes == 0) return;
  if (offset + bytes > size_) throw std::out_of_range("gpu::Buffer::download past the end");
  if (mapped_) {
    std::memcpy(data, static_cast<const char*>(mapped_) + offset, bytes);
    return;
  }
  Buffer staging(context, bytes, vk::BufferUsageFlagBits::eTransferDst, MemoryIntent::Readback);
  context.submitAndWait([&](const vk::raii::CommandBuffer& cmd) {
    // Earlier writes by any stage are visible to the copy.
    vk::MemoryBarrier before(vk::AccessFlagBits::eMemoryWrite, vk::AccessFlagBits::eTransferRead);
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eAllCommands,
                        vk::PipelineStageFlagBits::eTransfer, {}, before, {}, {});
    cmd.copyBuffer(*buffer_, staging.handle(), vk::BufferCopy(offset, 0, bytes));
    vk::MemoryBarrier after(vk::AccessFlagBits::eTransferWrite, vk::AccessFlagBits::eHostRead);
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eTransfer, vk::PipelineStageFlagBits::eHost, {},
                        after, {}, {});
  });
  std::memcpy(data, staging.mapped(), bytes);
}

UploadRing::UploadRing(const Context& context, vk::DeviceSize size, vk::BufferUsageFlags usage,
                       std::uint32_t count) {
  assert(count > 0);
  buffers_.reserve(count);
  for (std::uint32_t i = 0; i < count; ++i)
    buffers_.emplace_back(context, size, usage, MemoryIntent::Upload);
}

void* UploadRing::write() {
  if (taken_) {
    newest_ = (newest_ + 1) % count();
    taken_ = false;
  }
  // Upload memory is host-visible by definition (MemoryIntent::Upload), so always mapped.
  return buffers_[newest_].mapped();
}

const Buffer& UploadRing::forFrame() {
  taken_ = true;
  return buffers_[newest_];
}

}  // namespace engine::gpu

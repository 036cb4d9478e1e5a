#include "engine/gpu/buffer.hpp"

#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "gpu/gpu_test_support.hpp"

namespace {

using engine::gpu::Buffer;
using engine::gpu::findMemoryType;
using engine::gpu::HostAccess;
using engine::gpu::MemoryIntent;
using Mem = vk::MemoryPropertyFlagBits;

vk::PhysicalDeviceMemoryProperties makeProperties(std::vector<vk::MemoryPropertyFlags> types) {
  vk::PhysicalDeviceMemoryProperties p;
  p.memoryHeapCount = 2;
  p.memoryTypeCount = static_cast<std::uint32_t>(types.size());
  for (std::size_t i = 0; i < types.size(); ++i) p.memoryTypes[i].propertyFlags = types[i];
  return p;
}

TEST(MemoryTypeChoice, OneTypeForEverythingOnAUnifiedDevice) {
  // lavapipe: one type, device-local, host-visible, coherent and cached.
  auto p = makeProperties(
      {Mem::eDeviceLocal | Mem::eHostVisible | Mem::eHostCoherent | Mem::eHostCached});
  for (auto intent : {MemoryIntent::DeviceLocal, MemoryIntent::Upload, MemoryIntent::Readback})
    EXPECT_EQ(findMemoryType(p, 0x1, intent), 0u);
}

TEST(MemoryTypeChoice, ByIntentOnADiscreteGpu) {
  auto p = makeProperties({
      Mem::eDeviceLocal,                                           // 0 VRAM
      Mem::eHostVisible | Mem::eHostCoherent,                      // 1 host, write-combined
      Mem::eHostVisible | Mem::eHostCoherent | Mem::eHostCached,   // 2 host, cached
      Mem::eDeviceLocal | Mem::eHostVisible | Mem::eHostCoherent,  // 3 BAR window
  });
  EXPECT_EQ(findMemoryType(p, 0xF, MemoryIntent::DeviceLocal), 0u);
  EXPECT_EQ(findMemoryType(p, 0xF, MemoryIntent::Upload), 1u);
  EXPECT_EQ(findMemoryType(p, 0xF, MemoryIntent::Readback), 2u);
  // Restricted by the buffer's memoryTypeBits.
  EXPECT_EQ(findMemoryType(p, 0x8, MemoryIntent::DeviceLocal), 3u);
  EXPECT_EQ(findMemoryType(p, 0x8, MemoryIntent::Upload), 3u);
  EXPECT_EQ(findMemoryType(p, 0x6, MemoryIntent::DeviceLocal), 1u);
  EXPECT_EQ(findMemoryType(p, 0x2, MemoryIntent::Readback), 1u);
}

TEST(MemoryTypeChoice, NothingFits) {
  auto p = makeProperties({Mem::eDeviceLocal, Mem::eHostVisible /* not coherent */,
                           Mem::eDeviceLocal | Mem::eLazilyAllocated});
  EXPECT_FALSE(findMemoryType(p, 0x7, MemoryIntent::Upload).has_value());
  EXPECT_FALSE(findMemoryType(p, 0x7, MemoryIntent::Readback).has_value());
  EXPECT_FALSE(findMemoryType(p, 0x0, MemoryIntent::DeviceLocal).has_value());
  EXPECT_FALSE(findMemoryType(p, 0x4, MemoryIntent::DeviceLocal).has_value());
  EXPECT_EQ(findMemoryType(p, 0x7, MemoryIntent::DeviceLocal), 0u);
}

class BufferTest : public test::GpuTest {};

std::vector<std::uint32_t> pattern(std::size_t n, std::uint32_t seed) {
  std::vector<std::uint32_t> v(n);
  std::iota(v.begin(), v.end(), seed);
  return v;
}

TEST_F(BufferTest, EveryIntentRoundTrips) {
  for (auto access : {HostAccess::Auto, HostAccess::Staged}) {
    for (auto intent : {MemoryIntent::DeviceLocal, MemoryIntent::Upload, MemoryIntent::Readback}) {
      SCOPED_TRACE(static_cast<int>(intent) * 10 + static_cast<int>(access));
      auto data = pattern(1000, 7 + static_cast<std::uint32_t>(intent));
      Buffer buffer(context(), data.size() * 4, vk::BufferUsageFlagBits::eStorageBuffer, intent,
                    access);
      EXPECT_EQ(buffer.size(), data.size() * 4);
      EXPECT_EQ(buffer.intent(), intent);
      if (access == HostAccess::Staged) {
        EXPECT_FALSE(buffer.hostVisible());
      } else if (intent != MemoryIntent::DeviceLocal) {
        EXPECT_TRUE(buffer.hostVisible());
      }
      buffer.upload(context(), std::span<const std::uint32_t>(data));
      // A partial write at an offset.
      std::uint32_t patch[2] = {0xdeadbeefu, 0xcafef00du};
      buffer.upload(context(), patch, sizeof(patch), 40);
      data[10] = patch[0];
      data[11] = patch[1];
      std::vector<std::uint32_t> back(data.size());
      buffer.download(context(), back.data(), back.size() * 4);
      EXPECT_EQ(back, data);
      std::uint32_t one = 0;
      buffer.download(context(), &one, 4, 44);
      EXPECT_EQ(one, patch[1]);
    }
  }
}

TEST_F(BufferTest, DeviceLocalIsMappedOnlyWhereThatIsAllThereIs) {
  Buffer buffer(context(), 64, vk::BufferUsageFlagBits::eStorageBuffer, MemoryIntent::DeviceLocal);
  auto memory = context().physicalDevice().getMemoryProperties();
  auto flags = memory.memoryTypes[buffer.memoryType()].propertyFlags;
  EXPECT_EQ(buffer.hostVisible(), bool(flags & Mem::eHostVisible));
  if (context().isDiscrete()) {
    EXPECT_FALSE(buffer.hostVisible());
  }
}

TEST_F(BufferTest, OutOfRangeTransfersThrow) {
  Buffer buffer(context(), 16, vk::BufferUsageFlagBits::eStorageBuffer, MemoryIntent::Upload);
  char bytes[32] = {};
  EXPECT_THROW(buffer.upload(context(), bytes, 32), std::out_of_range);
  EXPECT_THROW(buffer.download(context(), bytes, 8, 12), std::out_of_range);
  EXPECT_THROW(Buffer(context(), 0, vk::BufferUsageFlagBits::eStorageBuffer, MemoryIntent::Upload),
               std::invalid_argument);
}

TEST_F(BufferTest, MovesKeepTheHandle) {
  Buffer a(context(), 64, vk::BufferUsageFlagBits::eStorageBuffer, MemoryIntent::Upload);
  vk::Buffer handle = a.handle();
  Buffer b = std::move(a);
  EXPECT_EQ(b.handle(), handle);
  Buffer c(context(), 32, vk::BufferUsageFlagBits::eStorageBuffer, MemoryIntent::Upload);
  c = std::move(b);
  EXPECT_EQ(c.handle(), handle);
  EXPECT_EQ(c.size(), 64u);
}

}  // namespace

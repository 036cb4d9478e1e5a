#include "engine/gpu/context.hpp"

#include <cstdlib>

#include <gtest/gtest.h>

#include "engine/gpu/buffer.hpp"
#include "engine/gpu/timestamps.hpp"
#include "gpu/gpu_test_support.hpp"

namespace {

using engine::gpu::Buffer;
using engine::gpu::Context;
using engine::gpu::ContextOptions;
using engine::gpu::MemoryIntent;

class ContextTest : public test::GpuTest {};

TEST_F(ContextTest, DescribesTheChosenDevice) {
  EXPECT_FALSE(context().deviceName().empty());
  EXPECT_GT(context().timestampPeriod(), 0.0);
  EXPECT_GE(context().properties().apiVersion, VK_API_VERSION_1_2);
  auto names = engine::gpu::listDevices();
  ASSERT_FALSE(names.empty());
  EXPECT_NE(std::find(names.begin(), names.end(), context().deviceName()), names.end());
}

TEST_F(ContextTest, PicksByNameSubstringCaseInsensitively) {
  std::string name = context().deviceName();
  ContextOptions options;
  options.deviceName = name.substr(0, 4);
  for (auto& c : options.deviceName) c = static_cast<char>(std::toupper(c));
  auto other = Context::create(options);
  ASSERT_TRUE(other.ok()) << other.error().message;
  EXPECT_EQ(other.value()->deviceName(), name);
}

TEST_F(ContextTest, AnUnknownNameIsAnErrorNamingTheDevices) {
  ContextOptions options;
  options.deviceName = "no-such-device-xyz";
  auto other = Context::create(options);
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().message.find("no Vulkan device found"), std::string::npos);
  EXPECT_NE(other.error().message.find(context().deviceName()), std::string::npos);
}

TEST_F(ContextTest, TheEnvironmentVariableChoosesWhenNoNameIsGiven) {
  ::setenv("ARAP_VULKAN_DEVICE", "no-such-device-xyz", 1);
  auto refused = Context::create(ContextOptions{});
  ::unsetenv("ARAP_VULKAN_DEVICE");
  EXPECT_FALSE(refused.ok());
  ContextOptions named;
  named.deviceName = context().deviceName();  // the option wins over the variable
  ::setenv("ARAP_VULKAN_DEVICE", "no-such-device-xyz", 1);
  auto chosen = Context::create(named);
  ::unsetenv("ARAP_VULKAN_DEVICE");
  EXPECT_TRUE(chosen.ok());
}

TEST_F(ContextTest, QueueFilterCanRefuseEveryFamily) {
  ContextOptions options;
  options.queueFilter = [](const vk::raii::PhysicalDevice&, std::uint32_t) { return false; };
  auto refused = Context::create(options);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("no Vulkan device found"), std::string::npos);
}

TEST_F(ContextTest, SubmitAndWaitRunsTheCommands) {
  Buffer buffer(context(), 256, vk::BufferUsageFlagBits::eTransferDst, MemoryIntent::Readback);
  context().submitAndWait([&](const vk::raii::CommandBuffer& cmd) {
    cmd.fillBuffer(buffer.handle(), 0, 256, 0x01020304u);
    vk::MemoryBarrier barrier(vk::AccessFlagBits::eTransferWrite, vk::AccessFlagBits::eHostRead);
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eTransfer, vk::PipelineStageFlagBits::eHost, {},
                        barrier, {}, {});
  });
  const auto* words = static_cast<const std::uint32_t*>(buffer.mapped());
  ASSERT_NE(words, nullptr);
  for (int i = 0; i < 64; ++i) ASSERT_EQ(words[i], 0x01020304u);
}

TEST_F(ContextTest, TimestampsIncreaseAcrossWork) {
  engine::gpu::TimestampQueries queries(context(), 3);
  if (!queries.supported()) GTEST_SKIP() << "no timestamps on this queue";
  Buffer buffer(context(), 1 << 20, vk::BufferUsageFlagBits::eTransferDst,
                MemoryIntent::DeviceLocal);
  context().submitAndWait([&](const vk::raii::CommandBuffer& cmd) {
    queries.reset(cmd);
    queries.write(cmd, 0, vk::PipelineStageFlagBits::eTopOfPipe);
    cmd.fillBuffer(buffer.handle(), 0, VK_WHOLE_SIZE, 0u);
    queries.write(cmd, 1);
    queries.write(cmd, 2);
  });
  auto ms = queries.readMilliseconds();
  ASSERT_EQ(ms.size(), 3u);
  EXPECT_EQ(ms[0], 0.0);
  EXPECT_GE(ms[1], 0.0);
  EXPECT_GE(ms[2], ms[1]);
  EXPECT_LT(ms[2], 10'000.0);
}

TEST(ContextWithoutDevice, MissingDriverIsACleanError) {
  // Point the loader at a driver list with nothing in it: creation must fail with a message.
  const char* old = std::getenv("VK_DRIVER_FILES");
  std::string saved = old ? old : "";
  ::setenv("VK_DRIVER_FILES", "/nonexistent/icd.json", 1);
  ::setenv("VK_ICD_FILENAMES", "/nonexistent/icd.json", 1);
  auto made = Context::create(ContextOptions{});
  if (old)
    ::setenv("VK_DRIVER_FILES", saved.c_str(), 1);
  else
    ::unsetenv("VK_DRIVER_FILES");
  ::unsetenv("VK_ICD_FILENAMES");
  ASSERT_FALSE(made.ok());
  EXPECT_NE(made.error().message.find("no Vulkan device found"), std::string::npos)
      << made.error().message;
}

}  // namespace

#pragma once
// GPU test helpers: one validated context per test process, skipping when there is no device,
// and a check that no validation message was printed.
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "engine/gpu/context.hpp"

namespace test {

/// The process's validated context, or nullptr (with the reason) when none can be made.
inline engine::gpu::Context* gpuContext(std::string* why = nullptr) {
  static std::string reason;
  static std::unique_ptr<engine::gpu::Context> context = [] {
    engine::gpu::ContextOptions options;
    options.validation = true;
    auto made = engine::gpu::Context::create(options);
    if (!made) {
      reason = made.error().message;
      return std::unique_ptr<engine::gpu::Context>();
    }
    return std::move(made.value());
  }();
  if (why) *why = reason;
  return context.get();
}

/// Fixture: skips without a device; fails when the test caused any validation message.
class GpuTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    context_ = gpuContext(&why);
    if (!context_) GTEST_SKIP() << "no Vulkan device: " << why;
    messagesBefore_ = context_->validationMessages();
  }
  void TearDown() override {
    if (context_) {
      EXPECT_EQ(context_->validationMessages(), messagesBefore_)
          << "validation layer messages (printed above)";
    }
  }
  engine::gpu::Context& context() { return *context_; }

 private:
  engine::gpu::Context* context_ = nullptr;
  std::uint32_t messagesBefore_ = 0;
};

}  // namespace test

#pragma once
// Timestamp queries: a pool of `count` slots written by a command buffer and read back after
// its fence has signalled, as milliseconds relative to slot 0 or between slots.
#include <cstdint>
#include <vector>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/context.hpp"

namespace engine::gpu {

class TimestampQueries {
 public:
  /// `count` slots. supported() is false when the queue has no timestamp bits; then writes are
  /// skipped and every reading is 0.
  TimestampQueries(const Context& context, std::uint32_t count);

  bool supported() const { return supported_; }
  std::uint32_t count() const { return count_; }

  /// Records the reset of every slot; must come before the first write in the same submission.
  void reset(const vk::raii::CommandBuffer& cmd) const;
  /// Records a timestamp into `slot` once the commands before it reach `stage`.
  void write(const vk::raii::CommandBuffer& cmd, std::uint32_t slot,
             vk::PipelineStageFlagBits stage = vk::PipelineStageFlagBits::eBottomOfPipe) const;
  /// Reads every slot (waits for the results), in milliseconds since slot 0.
  std::vector<double> readMilliseconds() const;

 private:
  vk::raii::QueryPool pool_ = nullptr;
  std::uint32_t count_ = 0;
  bool supported_ = false;
  double msPerTick_ = 0;
  std::uint64_t validMask_ = 0;
};

}  // namespace engine::gpu

#include "engine/gpu/timestamps.hpp"

namespace engine::gpu {

TimestampQueries::TimestampQueries(const Context& context, std::uint32_t count) : count_(count) {
  auto families = context.physicalDevice().getQueueFamilyProperties();
  std::uint32_t bits = families[context.queueFamily()].timestampValidBits;
  supported_ = bits > 0 && count > 0 && context.timestampPeriod() > 0;
  if (!supported_) return;
  validMask_ = bits >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << bits) - 1);
  msPerTick_ = context.timestampPeriod() * 1e-6;
  pool_ = vk::raii::QueryPool(context.device(),
                              vk::QueryPoolCreateInfo({}, vk::QueryType::eTimestamp, count));
}

void TimestampQueries::reset(const vk::raii::CommandBuffer& cmd) const {
  if (supported_) cmd.resetQueryPool(*pool_, 0, count_);
}

void TimestampQueries::write(const vk::raii::CommandBuffer& cmd, std::uint32_t slot,
                             vk::PipelineStageFlagBits stage) const {
  if (supported_) cmd.writeTimestamp(stage, *pool_, slot);
}

std::vector<double> TimestampQueries::readMilliseconds() const {
  std::vector<double> ms(count_, 0.0);
  if (!supported_) return ms;
  auto [result, ticks] = pool_.getResults<std::uint64_t>(
      0, count_, count_ * sizeof(std::uint64_t), sizeof(std::uint64_t),
      vk::QueryResultFlagBits::e64 | vk::QueryResultFlagBits::eWait);
  if (result != vk::Result::eSuccess) return ms;
  // Differences modulo the valid bits, so that a wrap between slots still reads right.
  for (std::uint32_t i = 1; i < count_; ++i)
    ms[i] = double((ticks[i] - ticks[0]) & validMask_) * msPerTick_;
  return ms;
}

}  // namespace engine::gpu

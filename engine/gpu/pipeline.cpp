#include "engine/gpu/pipeline.hpp"

#include <vector>

namespace engine::gpu {

vk::raii::DescriptorSetLayout makeStorageBufferSetLayout(const Context& context,
                                                         std::uint32_t count,
                                                         vk::ShaderStageFlags stages) {
  std::vector<vk::DescriptorSetLayoutBinding> bindings;
  for (std::uint32_t b = 0; b < count; ++b)
    bindings.emplace_back(b, vk::DescriptorType::eStorageBuffer, 1, stages);
  return vk::raii::DescriptorSetLayout(context.device(),
                                       vk::DescriptorSetLayoutCreateInfo({}, bindings));
}

vk::raii::Pipeline makeComputePipeline(const Context& context,
                                       const vk::raii::PipelineLayout& layout,
                                       std::span<const std::uint32_t> spirv,
                                       std::span<const std::uint32_t> specialization) {
  vk::raii::ShaderModule module(context.device(),
                                vk::ShaderModuleCreateInfo({}, spirv.size_bytes(), spirv.data()));
  std::vector<vk::SpecializationMapEntry> entries;
  for (std::uint32_t k = 0; k < specialization.size(); ++k) entries.emplace_back(k, 4 * k, 4);
  const vk::SpecializationInfo info(static_cast<std::uint32_t>(entries.size()), entries.data(),
                                    specialization.size_bytes(), specialization.data());
  vk::PipelineShaderStageCreateInfo stage({}, vk::ShaderStageFlagBits::eCompute, *module, "main",
                                          specialization.empty() ? nullptr : &info);
  // The module may go once the pipeline exists.
  return vk::raii::Pipeline(context.device(), nullptr,
                            vk::ComputePipelineCreateInfo({}, stage, *layout));
}

}  // namespace engine::gpu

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
                                       std::span<const std::uint32_t> spirv) {
  vk::raii::ShaderModule module(context.device(),
                                vk::ShaderModuleCreateInfo({}, spirv.size_bytes(), spirv.data()));
  vk::PipelineShaderStageCreateInfo stage({}, vk::ShaderStageFlagBits::eCompute, *module, "main");
  // The module may go once the pipeline exists.
  return vk::raii::Pipeline(context.device(), nullptr,
                            vk::ComputePipelineCreateInfo({}, stage, *layout));
}

}  // namespace engine::gpu

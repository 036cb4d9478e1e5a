#pragma once
// Compute pipelines from embedded SPIR-V, and the descriptor plumbing for storage buffers.
#include <cstdint>
#include <span>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/context.hpp"

namespace engine::gpu {

/// A set layout of `count` storage buffers at bindings 0 .. count − 1, visible to `stages`.
vk::raii::DescriptorSetLayout makeStorageBufferSetLayout(const Context& context,
                                                         std::uint32_t count,
                                                         vk::ShaderStageFlags stages);

/// A compute pipeline running `main` of `spirv` (a glslc `-mfmt=num` array).
/// `specialization[k]` is the value of the 32-bit specialization constant with constant_id k;
/// the driver compiles the branches they turn off away.
vk::raii::Pipeline makeComputePipeline(const Context& context,
                                       const vk::raii::PipelineLayout& layout,
                                       std::span<const std::uint32_t> spirv,
                                       std::span<const std::uint32_t> specialization = {});

/// Number of workgroups of `groupSize` invocations covering `count` items.
inline std::uint32_t groupCount(std::size_t count, std::uint32_t groupSize) {
  return static_cast<std::uint32_t>((count + groupSize - 1) / groupSize);
}

}  // namespace engine::gpu

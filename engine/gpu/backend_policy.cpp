#include "engine/gpu/backend_policy.hpp"

#include "engine/gpu/context.hpp"

namespace engine::gpu {

std::string autoBackendRefusal(const Context& context) {
  const auto type = context.properties().deviceType;
  if (type == vk::PhysicalDeviceType::eDiscreteGpu ||
      type == vk::PhysicalDeviceType::eIntegratedGpu)
    return {};
  return context.deviceName() + " runs on the CPU, where the CPU step is faster";
}

}  // namespace engine::gpu

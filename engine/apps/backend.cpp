#include "backend.hpp"

#ifdef ARAP_WITH_GPU
#include "engine/gpu/backend_policy.hpp"
#include "engine/gpu/context.hpp"
#include "engine/gpu/gpu_local_step.hpp"
#endif

namespace app {

arap::Result<BackendChoice> makeLocalStep(Backend backend, const arap::ArapModel& model,
                                          [[maybe_unused]] const std::string& deviceName) {
  if (backend == Backend::Cpu) return BackendChoice{arap::makeCpuLocalStep(model), "cpu", ""};
#ifdef ARAP_WITH_GPU
  engine::gpu::ContextOptions options;
  options.deviceName = deviceName;
  auto context = engine::gpu::Context::create(options);
  if (!context) {
    if (backend == Backend::Gpu) return context.error();
    return BackendChoice{arap::makeCpuLocalStep(model), "cpu", context.error().message};
  }
  if (backend == Backend::Auto)
    if (std::string refusal = engine::gpu::autoBackendRefusal(*context.value()); !refusal.empty())
      return BackendChoice{arap::makeCpuLocalStep(model), "cpu", std::move(refusal)};
  auto gpu = engine::GpuLocalStep::create(std::move(context.value()), model);
  if (gpu.ok()) return BackendChoice{std::move(gpu.value()), "gpu", ""};
  if (backend == Backend::Gpu) return gpu.error();
  return BackendChoice{arap::makeCpuLocalStep(model), "cpu", gpu.error().message};
#else
  if (backend == Backend::Gpu)
    return arap::makeError("--backend gpu: this build has no Vulkan support");
  return BackendChoice{arap::makeCpuLocalStep(model), "cpu", "this build has no Vulkan support"};
#endif
}

}  // namespace app

#include "backend.hpp"

#ifdef ARAP_WITH_GPU
#include "engine/gpu/gpu_local_step.hpp"
#endif

namespace app {

arap::Result<BackendChoice> makeLocalStep(Backend backend, const arap::ArapModel& model,
                                          [[maybe_unused]] const std::string& deviceName) {
  if (backend == Backend::Cpu) return BackendChoice{arap::makeCpuLocalStep(model), "cpu", ""};
#ifdef ARAP_WITH_GPU
  auto gpu = engine::makeGpuLocalStep(model, engine::GpuLocalStepOptions{.deviceName = deviceName});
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

#pragma once
// Chooses the local step by name: cpu, gpu, or auto (the GPU step on a discrete or integrated
// GPU, the CPU step otherwise, lavapipe included).
#include <memory>
#include <string>

#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"

namespace app {

enum class Backend { Cpu, Gpu, Auto };

struct BackendChoice {
  std::unique_ptr<arap::LocalStep> step;
  std::string name;    // "cpu" or "gpu"
  std::string reason;  // why auto fell back to the CPU, empty otherwise
};

/// `--backend` values accepted by the tools.
inline const char* kBackendHelp =
    "local step: cpu, gpu or auto (GPU on a discrete or integrated GPU, else CPU)";

/// Gpu fails (exit 2 in the tools) when no Vulkan device is usable; Auto falls back to the CPU
/// and says why in `reason`.
arap::Result<BackendChoice> makeLocalStep(Backend backend, const arap::ArapModel& model,
                                          const std::string& deviceName = {});

}  // namespace app

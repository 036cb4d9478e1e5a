#pragma once
// What `--backend auto` takes, the same for the command-line tools and the editor: the GPU
// local step on a discrete or integrated GPU, the CPU step on any other device. A CPU device
// (lavapipe) runs the shaders on the same cores as the CPU step, and on this project's meshes
// it is not the faster of the two (gpu_bench measures both).
#include <string>

namespace engine::gpu {

class Context;

/// Why `auto` takes the CPU step on `context`'s device; empty when it takes the GPU step.
std::string autoBackendRefusal(const Context& context);

}  // namespace engine::gpu

#pragma once
// The ARAP local step in compute shaders: per-vertex covariance and closest rotation, then the
// right-hand side of the global step (and the per-vertex energy when asked). Topology, weights
// and rest positions are uploaded once; each fit() uploads the current positions as floats,
// runs two dispatches and reads back b (and R, E) as doubles.
//
// The positions buffer is the one the editor draws: after fit() it holds the positions that
// were fitted; setPositions() replaces them (e.g. with the solver's result) and recomputes the
// normals. Neither may run while a frame that reads these buffers is still in flight.
#include <cstdint>
#include <memory>
#include <string>

#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"

namespace engine {

namespace gpu {
class Buffer;
class Context;
}  // namespace gpu

struct GpuLocalStepOptions {
  std::string deviceName;   // substring of the device name; empty: see gpu::ContextOptions
  bool validation = false;  // Vulkan validation layer (tests turn it on)
};

/// Milliseconds spent by the last fit(). GPU phases come from timestamp queries (0 when the
/// device has none); host phases from the wall clock.
struct GpuLocalStepTimings {
  double convertInMs = 0;   // host: double → float of the current positions
  double uploadMs = 0;      // GPU: staging copy of the positions (0 where memory is shared)
  double rotationsMs = 0;   // GPU: covariance, closest rotation (both passes) and energy
  double rhsMs = 0;         // GPU: right-hand side
  double downloadMs = 0;    // GPU: copies into readback memory (0 where memory is shared)
  double convertOutMs = 0;  // host: float → double of what was asked for
  double totalMs = 0;       // host: the whole fit(), submission and waiting included
  /// Vertices whose warm-started Newton steps did not settle and took the robust fit.
  std::uint32_t fallbackVertices = 0;
};

class GpuLocalStep final : public arap::LocalStep {
 public:
  /// On a context shared with the renderer. `context` and `model` must outlive the step.
  static arap::Result<std::unique_ptr<GpuLocalStep>> create(const gpu::Context& context,
                                                            const arap::ArapModel& model);
  /// Owning its context. `model` must outlive the step.
  static arap::Result<std::unique_ptr<GpuLocalStep>> create(std::unique_ptr<gpu::Context> context,
                                                            const arap::ArapModel& model);
  ~GpuLocalStep() override;
  GpuLocalStep(const GpuLocalStep&) = delete;
  GpuLocalStep& operator=(const GpuLocalStep&) = delete;

  /// "gpu (<device name>)".
  std::string name() const override;
  /// `current` is #V by 3. Writes out.rhs, out.rotations and out.energy where set.
  void fit(const arap::Positions& current, const arap::FitRequest& out) override;

  /// Uploads `positions` (#V by 3) into the positions buffer and recomputes the normals; returns
  /// once both are done.
  void setPositions(const arap::Positions& positions);

  /// #V × 3 floats, usable as a vertex buffer and a storage buffer.
  const gpu::Buffer& positionsBuffer() const;
  /// #V × 3 floats of unit normals (from the last setPositions()), vertex + storage usage.
  const gpu::Buffer& normalsBuffer() const;
  /// #F × 3 uint32 corner indices, usable as an index buffer.
  const gpu::Buffer& trianglesBuffer() const;

  const GpuLocalStepTimings& lastTimings() const;
  const gpu::Context& context() const;

  struct Impl;

 private:
  explicit GpuLocalStep(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The local step on its own context (the CLI's `--backend gpu`). Fails with a message when
/// there is no usable Vulkan device or the mesh does not fit the device's limits.
arap::Result<std::unique_ptr<arap::LocalStep>> makeGpuLocalStep(const arap::ArapModel& model,
                                                                const GpuLocalStepOptions& options);

}  // namespace engine

#pragma once
// The ARAP local step in compute shaders: per-vertex (for the elements energy, per-element)
// covariance and closest rotation, then the right-hand side of the global step (and the energy
// when asked); on a planar model (dimension 2) the rotations are about z. Topology, weights
// and rest data are uploaded once; each fit() uploads the current positions as floats, runs the
// rotation and right-hand-side passes and reads back b (and R, E) as doubles. The rotations stay
// on the device between fits: each fit starts from the last one's (and sr_arap reads them).
//
// Threads: fit() may run on a worker thread while another thread renders on the same context.
// It submits under the context's queue mutex, waits on its own fence, and touches only its own
// buffers: it reads the borrowed DeviceMesh's triangles and face lists (never written after
// creation) and never its positions, which the caller publishes (DeviceMesh::publish) from the
// thread that renders. One thread at a time may call fit() on one step.
//
// Faults: a fit on a lost device throws (vk::DeviceLostError); arap::Session then goes on with
// the CPU step. For tests, ARAP_FAULT_GPU_FAIL_AFTER=N in the environment when the step is made
// lets N fits succeed and makes every later one throw so.
#include <cstdint>
#include <memory>
#include <string>

#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"

namespace engine {

namespace gpu {
class Context;
class DeviceMesh;
}  // namespace gpu

struct GpuLocalStepOptions {
  std::string deviceName;   // substring of the device name; empty: see gpu::ContextOptions
  bool validation = false;  // Vulkan validation layer (tests turn it on)
};

/// Milliseconds spent by the last fit(). GPU times come from timestamp queries, only with
/// GpuLocalStep::setPhaseTimings (0 without, or when the device has none); host phases from
/// the wall clock.
struct GpuLocalStepTimings {
  double gpuMs = 0;         // GPU: the whole submission, upload to download
  double convertInMs = 0;   // host: double → float of the current positions
  double uploadMs = 0;      // GPU: staging copy of the positions (0 where memory is shared)
  double rotationsMs = 0;   // GPU: covariance, closest rotation (both passes) and energy
  double rhsMs = 0;         // GPU: right-hand side
  double downloadMs = 0;    // GPU: copies into readback memory (0 where memory is shared)
  double convertOutMs = 0;  // host: float → double of what was asked for
  double totalMs = 0;       // host: the whole fit(), submission and waiting included
  /// Vertices (elements) whose warm-started Newton steps did not settle and took the robust fit.
  std::uint32_t fallbackVertices = 0;
};

class GpuLocalStep final : public arap::LocalStep {
 public:
  /// On a context shared with the renderer, reading the triangles and face lists of `mesh`
  /// (made from model.rest and model.topology on the same context) or, when null, of a device
  /// mesh of its own. `context`, `model` and `mesh` must outlive the step.
  static arap::Result<std::unique_ptr<GpuLocalStep>> create(const gpu::Context& context,
                                                            const arap::ArapModel& model,
                                                            const gpu::DeviceMesh* mesh = nullptr);
  /// Owning its context. `model` must outlive the step.
  static arap::Result<std::unique_ptr<GpuLocalStep>> create(std::unique_ptr<gpu::Context> context,
                                                            const arap::ArapModel& model);
  ~GpuLocalStep() override;
  GpuLocalStep(const GpuLocalStep&) = delete;
  GpuLocalStep& operator=(const GpuLocalStep&) = delete;

  /// "gpu (<device name>)".
  std::string name() const override;
  /// Float arithmetic on the device.
  double precision() const override { return std::numeric_limits<float>::epsilon(); }
  /// `current` is #V by 3. Writes out.rhs, out.rotations and out.energy where set.
  void fit(const arap::Positions& current, const arap::FitRequest& out) override;

  const GpuLocalStepTimings& lastTimings() const;
  /// Times each GPU phase of the fits that follow (upload, rotations, right-hand side,
  /// download) with timestamp queries. Off by default: lavapipe waits for all its threads at
  /// every timestamp, which cost a fit 0.2 of 1.8 ms at 12k vertices and 4 of 14 ms at 134k.
  void setPhaseTimings(bool on);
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

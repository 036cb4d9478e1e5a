#include "engine/gpu/gpu_local_step.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <optional>
#include <span>
#include <vector>

#include "arap_shared.h"
#include "engine/gpu/buffer.hpp"
#include "engine/gpu/context.hpp"
#include "engine/gpu/pipeline.hpp"
#include "engine/gpu/timestamps.hpp"

namespace engine {

namespace {

namespace sh = gpu::shader;
using gpu::Buffer;
using gpu::MemoryIntent;

const std::uint32_t kRotationsSpokes[] = {
#include "shaders/arap_rotations_spokes.comp.inc"
};
const std::uint32_t kRhsSpokes[] = {
#include "shaders/arap_rhs_spokes.comp.inc"
};
const std::uint32_t kRotationsRims[] = {
#include "shaders/arap_rotations_rims.comp.inc"
};
const std::uint32_t kRhsRims[] = {
#include "shaders/arap_rhs_rims.comp.inc"
};
const std::uint32_t kNormals[] = {
#include "shaders/arap_normals.comp.inc"
};

// The one place where CPU doubles become shader floats and back.
void toFloat(std::span<const double> in, float* out) {
  std::transform(in.begin(), in.end(), out, [](double v) { return static_cast<float>(v); });
}
void toDouble(const float* in, std::span<double> out) {
  std::transform(in, in + out.size(), out.begin(), [](float v) { return static_cast<double>(v); });
}
std::vector<float> toFloat(std::span<const double> in) {
  std::vector<float> out(in.size());
  toFloat(in, out.data());
  return out;
}

double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// Timestamp slots of a fit.
enum Slot : std::uint32_t { kStart, kUploaded, kRotated, kRhsDone, kDownloaded, kSlotCount };

void memoryBarrier(const vk::raii::CommandBuffer& cmd, vk::PipelineStageFlags srcStage,
                   vk::AccessFlags srcAccess, vk::PipelineStageFlags dstStage,
                   vk::AccessFlags dstAccess) {
  cmd.pipelineBarrier(srcStage, dstStage, {}, vk::MemoryBarrier(srcAccess, dstAccess), {}, {});
}

}  // namespace

struct GpuLocalStep::Impl {
  Impl(std::unique_ptr<gpu::Context> ownedContext, const gpu::Context& ctx,
       const arap::ArapModel& m)
      : owned(std::move(ownedContext)), context(ctx), model(m) {}

  void createBuffers();
  void createPipelines();
  void recordFit(const vk::raii::CommandBuffer& cmd, bool energy) const;
  void recordPublish(const vk::raii::CommandBuffer& cmd) const;
  void recordPositionsUpload(const vk::raii::CommandBuffer& cmd) const;
  void submitAndWait(const vk::raii::CommandBuffer& cmd) const;
  float* positionsTarget() const;
  const float* result(std::uint32_t binding) const;
  const Buffer& buffer(std::uint32_t binding) const { return buffers[binding]; }
  bool staged() const { return !buffer(sh::kBindPositions).hostVisible(); }

  // Members in creation order; destroyed in reverse, so everything made on the device goes
  // before an owned context.
  std::unique_ptr<gpu::Context> owned;  // null when the context is shared
  const gpu::Context& context;
  const arap::ArapModel& model;
  std::size_t vertexCount = 0;
  std::vector<Buffer> buffers;             // indexed by binding (arap_shared.h)
  std::optional<Buffer> positionsStaging;  // where the positions buffer is not host-visible
  std::optional<Buffer> readRotations, readRhs, readEnergy;  // likewise for the results
  vk::raii::DescriptorSetLayout setLayout = nullptr;
  vk::raii::PipelineLayout pipelineLayout = nullptr;
  vk::raii::Pipeline rotationsPipeline = nullptr;
  vk::raii::Pipeline rhsPipeline = nullptr;
  vk::raii::Pipeline normalsPipeline = nullptr;
  vk::raii::DescriptorPool descriptorPool = nullptr;
  vk::raii::DescriptorSet descriptorSet = nullptr;  // freed before its pool
  std::optional<gpu::TimestampQueries> queries;
  vk::raii::CommandPool commandPool = nullptr;
  vk::raii::CommandBuffers commands = nullptr;  // fit, fit with energy, publish; before the pool
  vk::raii::Fence fence = nullptr;
  GpuLocalStepTimings timings;
};

void GpuLocalStep::Impl::createBuffers() {
  const arap::Topology& topo = model.topology;
  const auto storage = vk::BufferUsageFlagBits::eStorageBuffer;
  const auto vertex = storage | vk::BufferUsageFlagBits::eVertexBuffer;
  const std::size_t n = vertexCount;
  const std::size_t faces = model.rest.faceCount();

  auto add = [&](std::uint32_t binding, std::size_t bytes, vk::BufferUsageFlags usage) {
    assert(buffers.size() == binding);
    (void)binding;
    // Never empty (a spokes model has no corner weights): Vulkan wants a non-zero size.
    buffers.emplace_back(context, std::max<std::size_t>(bytes, 4), usage,
                         MemoryIntent::DeviceLocal);
  };
  add(sh::kBindOffsets, topo.offsets.size() * 4, storage);
  add(sh::kBindNeighbors, topo.neighbors.size() * 4, storage);
  add(sh::kBindEdgeWeights, model.edgeWeights.size() * 4, storage);
  add(sh::kBindRest, n * 12, storage);
  add(sh::kBindPositions, n * 12, vertex);
  add(sh::kBindRotations, n * 36, storage);
  add(sh::kBindRhs, n * 12, storage);
  add(sh::kBindEnergy, n * 4, storage);
  add(sh::kBindFaceOffsets, topo.faceOffsets.size() * 4, storage);
  add(sh::kBindFaceIds, topo.faceIds.size() * 4, storage);
  add(sh::kBindTriangles, faces * 12, storage | vk::BufferUsageFlagBits::eIndexBuffer);
  add(sh::kBindCornerWeights, model.cornerWeights.size() * 4, storage);
  add(sh::kBindNormals, n * 12, vertex);

  auto put = [&](std::uint32_t binding, const void* data, std::size_t bytes) {
    buffers[binding].upload(context, data, bytes);
  };
  auto putFloats = [&](std::uint32_t binding, std::span<const double> values) {
    auto floats = toFloat(values);
    put(binding, floats.data(), floats.size() * 4);
  };
  put(sh::kBindOffsets, topo.offsets.data(), topo.offsets.size() * 4);
  put(sh::kBindNeighbors, topo.neighbors.data(), topo.neighbors.size() * 4);
  putFloats(sh::kBindEdgeWeights, model.edgeWeights);
  putFloats(sh::kBindRest, {model.rest.positions.data(), n * 3});
  put(sh::kBindFaceOffsets, topo.faceOffsets.data(), topo.faceOffsets.size() * 4);
  put(sh::kBindFaceIds, topo.faceIds.data(), topo.faceIds.size() * 4);
  put(sh::kBindTriangles, model.rest.triangles.data(), faces * 12);
  putFloats(sh::kBindCornerWeights, model.cornerWeights);

  if (staged()) {
    positionsStaging.emplace(context, n * 12, vk::BufferUsageFlagBits::eTransferSrc,
                             MemoryIntent::Upload);
  }
  auto readback = [&](std::optional<Buffer>& out, std::uint32_t binding) {
    if (!buffer(binding).hostVisible())
      out.emplace(context, buffer(binding).size(), vk::BufferUsageFlagBits::eTransferDst,
                  MemoryIntent::Readback);
  };
  readback(readRotations, sh::kBindRotations);
  readback(readRhs, sh::kBindRhs);
  readback(readEnergy, sh::kBindEnergy);
}

void GpuLocalStep::Impl::createPipelines() {
  const auto& device = context.device();
  setLayout = gpu::makeStorageBufferSetLayout(context, sh::kBindingCount,
                                              vk::ShaderStageFlagBits::eCompute);
  vk::PushConstantRange push(vk::ShaderStageFlagBits::eCompute, 0, sizeof(sh::LocalStepPush));
  vk::DescriptorSetLayout layouts[] = {*setLayout};
  pipelineLayout =
      vk::raii::PipelineLayout(device, vk::PipelineLayoutCreateInfo({}, layouts, push));
  const bool spokes = model.energyType == arap::EnergyType::Spokes;
  rotationsPipeline = gpu::makeComputePipeline(
      context, pipelineLayout,
      spokes ? std::span<const std::uint32_t>(kRotationsSpokes) : kRotationsRims);
  rhsPipeline = gpu::makeComputePipeline(
      context, pipelineLayout, spokes ? std::span<const std::uint32_t>(kRhsSpokes) : kRhsRims);
  normalsPipeline = gpu::makeComputePipeline(context, pipelineLayout, kNormals);

  vk::DescriptorPoolSize size(vk::DescriptorType::eStorageBuffer, sh::kBindingCount);
  descriptorPool = vk::raii::DescriptorPool(
      device,
      vk::DescriptorPoolCreateInfo(vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 1, size));
  descriptorSet = std::move(
      vk::raii::DescriptorSets(device, vk::DescriptorSetAllocateInfo(*descriptorPool, layouts))
          .front());
  std::vector<vk::DescriptorBufferInfo> infos;
  for (const auto& b : buffers) infos.emplace_back(b.handle(), 0, VK_WHOLE_SIZE);
  std::vector<vk::WriteDescriptorSet> writes;
  for (std::uint32_t b = 0; b < sh::kBindingCount; ++b)
    writes.emplace_back(*descriptorSet, b, 0, vk::DescriptorType::eStorageBuffer, nullptr,
                        infos[b]);
  device.updateDescriptorSets(writes, {});

  queries.emplace(context, kSlotCount);
  commandPool = vk::raii::CommandPool(device, vk::CommandPoolCreateInfo({}, context.queueFamily()));
  commands = vk::raii::CommandBuffers(
      device, vk::CommandBufferAllocateInfo(*commandPool, vk::CommandBufferLevel::ePrimary, 3));
  recordFit(commands[0], false);
  recordFit(commands[1], true);
  recordPublish(commands[2]);
  fence = vk::raii::Fence(device, vk::FenceCreateInfo());
}

// Waits for whatever earlier submissions did with these buffers, then copies the staged
// positions in where the positions buffer is not host-visible.
void GpuLocalStep::Impl::recordPositionsUpload(const vk::raii::CommandBuffer& cmd) const {
  using Stage = vk::PipelineStageFlagBits;
  using Access = vk::AccessFlagBits;
  memoryBarrier(cmd, Stage::eAllCommands, Access::eMemoryWrite, Stage::eAllCommands,
                Access::eMemoryRead | Access::eMemoryWrite);
  if (staged()) {
    cmd.copyBuffer(positionsStaging->handle(), buffer(sh::kBindPositions).handle(),
                   vk::BufferCopy(0, 0, vertexCount * 12));
    memoryBarrier(cmd, Stage::eTransfer, Access::eTransferWrite, Stage::eComputeShader,
                  Access::eShaderRead);
  }
}

void GpuLocalStep::Impl::recordFit(const vk::raii::CommandBuffer& cmd, bool energy) const {
  using Stage = vk::PipelineStageFlagBits;
  using Access = vk::AccessFlagBits;
  const sh::LocalStepPush push{static_cast<std::uint32_t>(vertexCount), energy ? 1u : 0u, 0, 0};
  const std::uint32_t groups = gpu::groupCount(vertexCount, sh::kLocalGroupSize);
  cmd.begin(vk::CommandBufferBeginInfo());
  queries->reset(cmd);
  queries->write(cmd, kStart, Stage::eTopOfPipe);
  // Whatever earlier submissions did with these buffers (the last fit, the renderer's draws)
  // is finished and visible before this one touches them.
  recordPositionsUpload(cmd);
  queries->write(cmd, kUploaded);
  cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, *pipelineLayout, 0, *descriptorSet, {});
  cmd.pushConstants<sh::LocalStepPush>(*pipelineLayout, vk::ShaderStageFlagBits::eCompute, 0, push);
  cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *rotationsPipeline);
  cmd.dispatch(groups, 1, 1);
  memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite, Stage::eComputeShader,
                Access::eShaderRead);
  queries->write(cmd, kRotated);
  cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *rhsPipeline);
  cmd.dispatch(groups, 1, 1);
  queries->write(cmd, kRhsDone);
  if (readRhs) {
    memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite, Stage::eTransfer,
                  Access::eTransferRead);
    auto copy = [&](std::uint32_t binding, const Buffer& to) {
      cmd.copyBuffer(buffer(binding).handle(), to.handle(), vk::BufferCopy(0, 0, to.size()));
    };
    copy(sh::kBindRhs, *readRhs);
    copy(sh::kBindRotations, *readRotations);
    if (energy) copy(sh::kBindEnergy, *readEnergy);
    memoryBarrier(cmd, Stage::eTransfer, Access::eTransferWrite, Stage::eHost, Access::eHostRead);
  } else {
    memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite, Stage::eHost,
                  Access::eHostRead);
  }
  queries->write(cmd, kDownloaded);
  cmd.end();
}

void GpuLocalStep::Impl::recordPublish(const vk::raii::CommandBuffer& cmd) const {
  using Stage = vk::PipelineStageFlagBits;
  using Access = vk::AccessFlagBits;
  const sh::LocalStepPush push{static_cast<std::uint32_t>(vertexCount), 0, 0, 0};
  cmd.begin(vk::CommandBufferBeginInfo());
  recordPositionsUpload(cmd);
  cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, *pipelineLayout, 0, *descriptorSet, {});
  cmd.pushConstants<sh::LocalStepPush>(*pipelineLayout, vk::ShaderStageFlagBits::eCompute, 0, push);
  cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *normalsPipeline);
  cmd.dispatch(gpu::groupCount(vertexCount, sh::kLocalGroupSize), 1, 1);
  // The renderer's later submissions read positions and normals as vertex attributes.
  memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite,
                Stage::eVertexInput | Stage::eVertexShader | Stage::eComputeShader,
                Access::eVertexAttributeRead | Access::eShaderRead);
  cmd.end();
}

void GpuLocalStep::Impl::submitAndWait(const vk::raii::CommandBuffer& cmd) const {
  context.device().resetFences(*fence);
  context.submit(*cmd, *fence);
  if (context.device().waitForFences(*fence, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
    throw std::runtime_error("GPU local step: waiting for the fence failed");
}

float* GpuLocalStep::Impl::positionsTarget() const {
  void* p = positionsStaging ? positionsStaging->mapped() : buffer(sh::kBindPositions).mapped();
  return static_cast<float*>(p);
}

const float* GpuLocalStep::Impl::result(std::uint32_t binding) const {
  const std::optional<Buffer>* copy = binding == sh::kBindRhs         ? &readRhs
                                      : binding == sh::kBindRotations ? &readRotations
                                                                      : &readEnergy;
  return static_cast<const float*>(*copy ? (*copy)->mapped() : buffer(binding).mapped());
}

GpuLocalStep::GpuLocalStep(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpuLocalStep::~GpuLocalStep() = default;

namespace {

arap::Result<std::unique_ptr<GpuLocalStep::Impl>> makeImpl(std::unique_ptr<gpu::Context> owned,
                                                           const gpu::Context& context,
                                                           const arap::ArapModel& model) {
  const std::size_t n = model.rest.vertexCount();
  if (n == 0) return arap::makeError("GPU local step: the mesh has no vertices");
  const auto& limits = context.properties().limits;
  const std::size_t largest =
      std::max({n * 36, model.topology.neighbors.size() * 4, model.topology.faceIds.size() * 4});
  if (largest > limits.maxStorageBufferRange)
    return arap::makeError("GPU local step: the mesh needs a " + std::to_string(largest) +
                           "-byte storage buffer, over the device's limit of " +
                           std::to_string(limits.maxStorageBufferRange));
  if (gpu::groupCount(n, sh::kLocalGroupSize) > limits.maxComputeWorkGroupCount[0])
    return arap::makeError("GPU local step: too many vertices for one dispatch");
  auto impl = std::make_unique<GpuLocalStep::Impl>(std::move(owned), context, model);
  impl->vertexCount = n;
  try {
    impl->createBuffers();
    impl->createPipelines();
  } catch (const std::exception& e) {
    return arap::makeError(std::string("GPU local step: ") + e.what());
  }
  return impl;
}

}  // namespace

arap::Result<std::unique_ptr<GpuLocalStep>> GpuLocalStep::create(const gpu::Context& context,
                                                                 const arap::ArapModel& model) {
  auto impl = makeImpl(nullptr, context, model);
  if (!impl) return impl.error();
  return std::unique_ptr<GpuLocalStep>(new GpuLocalStep(std::move(impl.value())));
}

arap::Result<std::unique_ptr<GpuLocalStep>> GpuLocalStep::create(
    std::unique_ptr<gpu::Context> context, const arap::ArapModel& model) {
  assert(context);
  const gpu::Context& ref = *context;
  auto impl = makeImpl(std::move(context), ref, model);
  if (!impl) return impl.error();
  return std::unique_ptr<GpuLocalStep>(new GpuLocalStep(std::move(impl.value())));
}

std::string GpuLocalStep::name() const {
  return "gpu (" + impl_->context.deviceName() + ")";
}

void GpuLocalStep::fit(const arap::Positions& current, const arap::FitRequest& out) {
  Impl& m = *impl_;
  const std::size_t n = m.vertexCount;
  assert(static_cast<std::size_t>(current.rows()) == n);
  const auto start = std::chrono::steady_clock::now();
  GpuLocalStepTimings t;

  toFloat({current.data(), n * 3}, m.positionsTarget());
  t.convertInMs = msSince(start);

  m.submitAndWait(m.commands[out.energy ? 1 : 0]);
  const auto ms = m.queries->readMilliseconds();
  t.uploadMs = ms[kUploaded] - ms[kStart];
  t.rotationsMs = ms[kRotated] - ms[kUploaded];
  t.rhsMs = ms[kRhsDone] - ms[kRotated];
  t.downloadMs = ms[kDownloaded] - ms[kRhsDone];

  const auto convertStart = std::chrono::steady_clock::now();
  if (out.rhs) {
    out.rhs->resize(static_cast<Eigen::Index>(n), 3);
    toDouble(m.result(sh::kBindRhs), {out.rhs->data(), n * 3});
  }
  if (out.rotations) {
    out.rotations->resize(static_cast<Eigen::Index>(n), 9);
    toDouble(m.result(sh::kBindRotations), {out.rotations->data(), n * 9});
  }
  if (out.energy) {
    // Summed in double: the per-vertex terms are float, their total should not lose more.
    const float* e = m.result(sh::kBindEnergy);
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += e[i];
    *out.energy = sum;
  }
  t.convertOutMs = msSince(convertStart);
  t.totalMs = msSince(start);
  m.timings = t;
}

void GpuLocalStep::setPositions(const arap::Positions& positions) {
  Impl& m = *impl_;
  assert(static_cast<std::size_t>(positions.rows()) == m.vertexCount);
  toFloat({positions.data(), m.vertexCount * 3}, m.positionsTarget());
  m.submitAndWait(m.commands[2]);
}

const gpu::Buffer& GpuLocalStep::positionsBuffer() const {
  return impl_->buffer(sh::kBindPositions);
}
const gpu::Buffer& GpuLocalStep::normalsBuffer() const {
  return impl_->buffer(sh::kBindNormals);
}
const gpu::Buffer& GpuLocalStep::trianglesBuffer() const {
  return impl_->buffer(sh::kBindTriangles);
}
const GpuLocalStepTimings& GpuLocalStep::lastTimings() const {
  return impl_->timings;
}
const gpu::Context& GpuLocalStep::context() const {
  return impl_->context;
}

arap::Result<std::unique_ptr<arap::LocalStep>> makeGpuLocalStep(
    const arap::ArapModel& model, const GpuLocalStepOptions& options) {
  gpu::ContextOptions contextOptions;
  contextOptions.deviceName = options.deviceName;
  contextOptions.validation = options.validation;
  auto context = gpu::Context::create(contextOptions);
  if (!context) return context.error();
  auto step = GpuLocalStep::create(std::move(context.value()), model);
  if (!step) return step.error();
  return std::unique_ptr<arap::LocalStep>(std::move(step.value()));
}

}  // namespace engine

#include "engine/gpu/gpu_local_step.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "arap_shared.h"
#include "engine/gpu/buffer.hpp"
#include "engine/gpu/context.hpp"
#include "engine/gpu/device_mesh.hpp"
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
const std::uint32_t kRotationsRims[] = {
#include "shaders/arap_rotations_rims.comp.inc"
};
const std::uint32_t kRotationsElements[] = {
#include "shaders/arap_rotations_elements.comp.inc"
};
const std::uint32_t kRhs[] = {
#include "shaders/arap_rhs.comp.inc"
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
// Written only with phase timings (GpuLocalStep::setPhaseTimings).
enum Slot : std::uint32_t { kStart, kUploaded, kRotated, kRhsDone, kDownloaded, kSlotCount };

void memoryBarrier(const vk::raii::CommandBuffer& cmd, vk::PipelineStageFlags srcStage,
                   vk::AccessFlags srcAccess, vk::PipelineStageFlags dstStage,
                   vk::AccessFlags dstAccess) {
  cmd.pipelineBarrier(srcStage, dstStage, {}, vk::MemoryBarrier(srcAccess, dstAccess), {}, {});
}

using Vec3 = Eigen::Vector3d;

// What the shaders read per one-ring entry and per vertex, made once per model in double (see
// arap_shared.h): the covariance is A_i = Σ_j (q_j − q_i) (w e)ᵀ, the right-hand side
// b_i = R_i c_i + Σ_j R_j g_ij.
struct Entries {
  std::vector<float> fit;   // 4 per entry: e, w
  std::vector<float> rhs;   // 4 per entry: g, 0
  std::vector<float> self;  // 4 per vertex: c, s
};

// The elements energy's entries: per element edge ab, (p_a − p_b, c^t_ab); per element t around
// vertex i (in the order of elements.ids), (v_it, t) with v_it = Σ_{j∈t, j≠i} c^t_ij (p_i − p_j);
// no self terms.
Entries makeElementEntries(const arap::ArapModel& model) {
  const arap::ElementData& el = model.elements;
  const arap::Positions& p = model.rest.positions;
  const auto corners = static_cast<std::size_t>(el.corners);
  const auto edges = static_cast<std::size_t>(el.edgesPerElement());
  const auto edgeOf = [&](std::size_t k) {
    return corners == 4 ? arap::kTetEdges[k] : arap::kTriangleEdges[k];
  };
  auto at = [&](std::uint32_t i) -> Vec3 { return p.row(i).transpose(); };
  Entries out;
  out.fit.resize(4 * edges * el.count());
  std::vector<Vec3> v(el.count() * corners, Vec3::Zero());  // v_it at corners·t + corner
  for (std::size_t t = 0; t < el.count(); ++t)
    for (std::size_t k = 0; k < edges; ++k) {
      const std::size_t a = t * corners + edgeOf(k)[0], b = t * corners + edgeOf(k)[1];
      const Vec3 e = at(el.vertices[a]) - at(el.vertices[b]);
      const double w = el.weights[t * edges + k];
      for (int d = 0; d < 3; ++d) out.fit[4 * (t * edges + k) + d] = static_cast<float>(e[d]);
      out.fit[4 * (t * edges + k) + 3] = static_cast<float>(w);
      v[a] += w * e;
      v[b] -= w * e;
    }
  const std::size_t n = model.rest.vertexCount();
  out.rhs.resize(4 * el.ids.size());
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t k = el.offsets[i]; k < el.offsets[i + 1]; ++k) {
      const std::uint32_t t = el.ids[k];
      // An element naming vertex i at two corners gives its sum to its first entry only.
      const auto listed = el.ids.begin() + el.offsets[i];
      Vec3 sum = Vec3::Zero();
      if (std::find(listed, el.ids.begin() + k, t) == el.ids.begin() + k)
        for (std::size_t c = 0; c < corners; ++c)
          if (el.vertices[t * corners + c] == i) sum += v[t * corners + c];
      for (int d = 0; d < 3; ++d) out.rhs[4 * k + d] = static_cast<float>(sum[d]);
      out.rhs[4 * k + 3] = std::bit_cast<float>(t);
    }
  out.self.assign(4 * n, 0.0f);
  return out;
}

Entries makeEntries(const arap::ArapModel& model) {
  if (model.energyType == arap::EnergyType::Elements) return makeElementEntries(model);
  const arap::Topology& t = model.topology;
  const arap::Positions& p = model.rest.positions;
  const std::size_t n = t.vertexCount(), entries = t.neighbors.size();
  std::vector<Vec3> m(entries, Vec3::Zero()), g(entries, Vec3::Zero()), c(n, Vec3::Zero());
  std::vector<double> w(entries, 1.0);
  auto at = [&](std::uint32_t i) -> Vec3 { return p.row(i).transpose(); };
  if (model.energyType != arap::EnergyType::SpokesAndRims) {
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k) {
        const Vec3 e = at(t.neighbors[k]) - at(i);
        m[k] = e;
        w[k] = model.edgeWeights[k];
        g[k] = -0.5 * w[k] * e;
        c[i] += g[k];
      }
  } else {
    const arap::Triangles& tri = model.rest.triangles;
    auto entryOf = [&](std::uint32_t i, std::uint32_t j) {
      for (std::uint32_t k = t.offsets[i]; k < t.offsets[i + 1]; ++k)
        if (t.neighbors[k] == j) return k;
      assert(false && "a face corner missing from the one-ring");
      return t.offsets[i];
    };
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t f = t.faceOffsets[i]; f < t.faceOffsets[i + 1]; ++f) {
        const std::uint32_t face = t.faceIds[f];
        // S_i's rim edges regrouped by neighbour: c (p_a − p_b)(q_a − q_b)ᵀ with
        // q_a − q_b = (q_a − q_i) − (q_b − q_i) gives c (p_a − p_b) to m_ia and its opposite
        // to m_ib.
        int corner = 0;
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t a = tri(face, (k + 1) % 3), b = tri(face, (k + 2) % 3);
          const Vec3 e = model.cornerWeights[3 * face + k] * (at(a) - at(b));
          if (a != i) m[entryOf(i, a)] += e;
          if (b != i) m[entryOf(i, b)] -= e;
          if (tri(face, k) == i) corner = k;
        }
        // b_i gains (R_i + R_j1 + R_j2) v_f, v_f = Σ_{j∈f, j≠i} c^f_ij/3 (p_i − p_j).
        const std::uint32_t j1 = tri(face, (corner + 1) % 3), j2 = tri(face, (corner + 2) % 3);
        const Vec3 v = model.cornerWeights[3 * face + (corner + 2) % 3] / 3.0 * (at(i) - at(j1)) +
                       model.cornerWeights[3 * face + (corner + 1) % 3] / 3.0 * (at(i) - at(j2));
        c[i] += v;
        g[entryOf(i, j1)] += v;
        g[entryOf(i, j2)] += v;
      }
  }
  Entries out;
  out.fit.resize(4 * entries);
  out.rhs.resize(4 * entries);
  out.self.resize(4 * n);
  for (std::size_t k = 0; k < entries; ++k)
    for (int d = 0; d < 3; ++d) {
      out.fit[4 * k + d] = static_cast<float>(m[k][d]);
      out.fit[4 * k + 3] = static_cast<float>(w[k]);
      out.rhs[4 * k + d] = static_cast<float>(g[k][d]);
    }
  for (std::size_t k = 0; k < entries; ++k)
    out.rhs[4 * k + 3] = std::bit_cast<float>(t.neighbors[k]);
  const bool smoothing = model.energyType == arap::EnergyType::SrArap;
  assert(!smoothing || model.rotationSmoothing.size() == n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) out.self[4 * i + d] = static_cast<float>(c[i][d]);
    out.self[4 * i + 3] = smoothing ? static_cast<float>(model.rotationSmoothing[i]) : 0.0f;
  }
  return out;
}

}  // namespace

struct GpuLocalStep::Impl {
  Impl(std::unique_ptr<gpu::Context> ownedContext, const gpu::Context& ctx,
       const arap::ArapModel& m, const gpu::DeviceMesh* borrowed)
      : owned(std::move(ownedContext)), context(ctx), model(m), mesh(borrowed) {}

  void createBuffers();
  void createPipelines();
  void recordFit(const vk::raii::CommandBuffer& cmd, bool energy, std::uint32_t parity) const;
  void recordFits();
  void recordPositionsUpload(const vk::raii::CommandBuffer& cmd) const;
  void submitAndWait(const vk::raii::CommandBuffer& cmd) const;
  float* positionsTarget() const;
  const float* result(std::uint32_t binding) const;
  const Buffer& buffer(std::uint32_t binding) const { return *bound[binding]; }
  bool staged() const { return !buffer(sh::kBindPositions).hostVisible(); }
  bool smoothing() const { return model.energyType == arap::EnergyType::SrArap; }
  bool elements() const { return model.energyType == arap::EnergyType::Elements; }

  // Members in creation order; destroyed in reverse, so everything made on the device goes
  // before an owned context.
  std::unique_ptr<gpu::Context> owned;  // null when the context is shared
  const gpu::Context& context;
  const arap::ArapModel& model;
  const gpu::DeviceMesh* mesh;                 // triangles and face lists; owned or borrowed
  std::unique_ptr<gpu::DeviceMesh> ownedMesh;  // null when borrowed
  std::size_t vertexCount = 0;
  std::size_t rotationCount = 0;  // #V, or #E for the elements energy
  std::vector<Buffer> buffers;    // this step's own, in binding order (reserved: never moved)
  std::array<const Buffer*, sh::kBindingCount> bound{};  // indexed by binding (arap_shared.h)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();      // the rest pose's bounding-box centre
  std::vector<vk::raii::BufferView> views;               // of the texel bindings, same index
  std::optional<Buffer> positionsStaging;  // where the positions buffer is not host-visible
  // Likewise for the results.
  std::optional<Buffer> readQuaternions, readRhs, readEnergy, readFallbacks;
  vk::raii::DescriptorSetLayout setLayout = nullptr;
  vk::raii::PipelineLayout pipelineLayout = nullptr;
  // [fallback][energy]: the Newton pass and the robust pass over its list; without, with energy.
  vk::raii::Pipeline rotationsPipelines[2][2] = {{nullptr, nullptr}, {nullptr, nullptr}};
  vk::raii::Pipeline rhsPipelines[2] = {nullptr, nullptr};
  vk::raii::DescriptorPool descriptorPool = nullptr;
  vk::raii::DescriptorSet descriptorSet = nullptr;  // freed before its pool
  std::optional<gpu::TimestampQueries> queries;
  vk::raii::CommandPool commandPool = nullptr;
  // fit without / with energy writing quaternion half 1, then half 0; before the pool.
  vk::raii::CommandBuffers commands = nullptr;
  vk::raii::Fence fence = nullptr;
  // The quaternion half the next fit writes (the other holds the last fit's rotations).
  std::uint32_t parity = 1;
  bool phaseTimings = false;  // the recorded fits time each phase (setPhaseTimings)
  GpuLocalStepTimings timings;
  // The fault hook (kFailAfterVariable): fits that succeed before every later one throws.
  std::optional<std::uint64_t> failAfter;
  std::uint64_t fits = 0;
};

// The format of each texel binding's view (arap_shared.h).
vk::Format texelFormat(std::uint32_t binding) {
  switch (binding) {
    case sh::kBindOffsets:
    case sh::kBindNeighbors:
    case sh::kBindFaceOffsets:
    case sh::kBindFaceIds:
    case sh::kBindTriangles:
    case sh::kBindElementCorners:
      return vk::Format::eR32Uint;
    case sh::kBindCornerWeights:
      return vk::Format::eR32Sfloat;
    default:
      return vk::Format::eR32G32B32A32Sfloat;
  }
}

void GpuLocalStep::Impl::createBuffers() {
  const arap::Topology& topo = model.topology;
  using Usage = vk::BufferUsageFlagBits;
  const std::size_t n = vertexCount, r = rotationCount;
  const bool rims = model.energyType == arap::EnergyType::SpokesAndRims;
  const Entries entries = makeEntries(model);

  if (!mesh) {
    ownedMesh = std::make_unique<gpu::DeviceMesh>(context, model.rest, topo);
    mesh = ownedMesh.get();
  }
  buffers.reserve(sh::kBindingCount);
  // A buffer of `bytes`, filled with `data` when there is any.
  auto add = [&](std::uint32_t binding, vk::BufferUsageFlags usage, std::size_t bytes,
                 const void* data = nullptr) {
    // Never empty (spokes needs no corner weights): Vulkan wants a non-zero size, and a texel
    // view a whole number of texels.
    Buffer& b = buffers.emplace_back(context, std::max<std::size_t>(bytes, 16), usage,
                                     MemoryIntent::DeviceLocal);
    if (data && bytes > 0) b.upload(context, data, bytes);
    bound[binding] = &b;
  };
  auto addFloats = [&](std::uint32_t binding, const std::vector<float>& values) {
    add(binding, Usage::eUniformTexelBuffer, values.size() * 4, values.data());
  };
  const auto texel = Usage::eUniformTexelBuffer;
  // The right-hand side gathers over the one-rings, or the elements around each vertex.
  const std::vector<std::uint32_t>& offsets = elements() ? model.elements.offsets : topo.offsets;
  add(sh::kBindOffsets, texel, offsets.size() * 4, offsets.data());
  add(sh::kBindNeighbors, texel, topo.neighbors.size() * 4, topo.neighbors.data());
  addFloats(sh::kBindFitEntries, entries.fit);
  addFloats(sh::kBindRhsEntries, entries.rhs);
  addFloats(sh::kBindSelfTerms, entries.self);
  add(sh::kBindPositions, texel, n * 16);
  // Both halves start at the identity: the warm start of the first fit, and sr_arap's R_j
  // before any fit. Bound twice: as texels to read, as a storage buffer to write.
  std::vector<float> identity(8 * r, 0.0f);
  for (std::size_t i = 0; i < 2 * r; ++i) identity[4 * i + 3] = 1.0f;
  add(sh::kBindLastQuaternions, texel | Usage::eStorageBuffer, identity.size() * 4,
      identity.data());
  bound[sh::kBindQuaternions] = bound[sh::kBindLastQuaternions];
  // The rest pose, the faces and their weights serve the spokes-and-rims energy only.
  std::vector<float> rest(rims ? 4 * n : 4);
  if (rims) gpu::toDeviceFloats(model.rest.positions, origin, rest.data(), 4);
  addFloats(sh::kBindRest, rest);
  bound[sh::kBindFaceOffsets] = &mesh->faceOffsets();
  bound[sh::kBindFaceIds] = &mesh->faceIds();
  bound[sh::kBindTriangles] = &mesh->triangles();
  addFloats(sh::kBindCornerWeights, toFloat(model.cornerWeights));
  add(sh::kBindElementCorners, texel, model.elements.vertices.size() * 4,
      model.elements.vertices.data());
  add(sh::kBindRhs, Usage::eStorageBuffer, n * 12);
  add(sh::kBindEnergy, Usage::eStorageBuffer, r * 4);
  add(sh::kBindFallbacks, Usage::eStorageBuffer | Usage::eIndirectBuffer, 16 + r * 4);

  for (std::uint32_t b = 0; b < sh::kTexelBindingCount; ++b)
    views.emplace_back(
        context.device(),
        vk::BufferViewCreateInfo({}, buffer(b).handle(), texelFormat(b), 0, VK_WHOLE_SIZE));

  if (staged()) {
    positionsStaging.emplace(context, n * 16, vk::BufferUsageFlagBits::eTransferSrc,
                             MemoryIntent::Upload);
  }
  auto readback = [&](std::optional<Buffer>& out, std::uint32_t binding, std::size_t bytes) {
    if (!buffer(binding).hostVisible())
      out.emplace(context, bytes, vk::BufferUsageFlagBits::eTransferDst, MemoryIntent::Readback);
  };
  readback(readQuaternions, sh::kBindLastQuaternions, r * 16);
  readback(readRhs, sh::kBindRhs, n * 12);
  readback(readEnergy, sh::kBindEnergy, r * 4);
  readback(readFallbacks, sh::kBindFallbacks, 16);
}

void GpuLocalStep::Impl::createPipelines() {
  const auto& device = context.device();
  std::vector<vk::DescriptorSetLayoutBinding> bindings;
  for (std::uint32_t b = 0; b < sh::kBindingCount; ++b)
    bindings.emplace_back(b,
                          b < sh::kTexelBindingCount ? vk::DescriptorType::eUniformTexelBuffer
                                                     : vk::DescriptorType::eStorageBuffer,
                          1, vk::ShaderStageFlagBits::eCompute);
  setLayout =
      vk::raii::DescriptorSetLayout(device, vk::DescriptorSetLayoutCreateInfo({}, bindings));
  vk::PushConstantRange push(vk::ShaderStageFlagBits::eCompute, 0, sizeof(sh::LocalStepPush));
  vk::DescriptorSetLayout layouts[] = {*setLayout};
  pipelineLayout =
      vk::raii::PipelineLayout(device, vk::PipelineLayoutCreateInfo({}, layouts, push));
  const bool rims = model.energyType == arap::EnergyType::SpokesAndRims;
  const std::span<const std::uint32_t> rotations =
      elements() ? std::span<const std::uint32_t>(kRotationsElements)
      : rims     ? std::span<const std::uint32_t>(kRotationsRims)
                 : kRotationsSpokes;
  const std::uint32_t smooth = smoothing() ? 1 : 0;
  const std::uint32_t planar = model.dimension == 2 ? 1 : 0;
  // Constant 4: the element shader's corners, the right-hand side's kElements.
  const auto corners = static_cast<std::uint32_t>(model.elements.corners);
  for (std::uint32_t energy = 0; energy < 2; ++energy) {
    for (std::uint32_t fallback = 0; fallback < 2; ++fallback) {
      // kEnergy, kSmoothing, kFallback, kPlanar, kCorners (arap_local.glsl and the shaders).
      const std::uint32_t constants[] = {energy, smooth, fallback, planar, corners};
      rotationsPipelines[fallback][energy] =
          gpu::makeComputePipeline(context, pipelineLayout, rotations, constants);
    }
    const std::uint32_t constants[] = {energy, smooth, 0, planar, elements() ? 1u : 0u};
    rhsPipelines[energy] = gpu::makeComputePipeline(context, pipelineLayout, kRhs, constants);
  }

  const vk::DescriptorPoolSize sizes[] = {
      {vk::DescriptorType::eUniformTexelBuffer, sh::kTexelBindingCount},
      {vk::DescriptorType::eStorageBuffer, sh::kBindingCount - sh::kTexelBindingCount}};
  descriptorPool = vk::raii::DescriptorPool(
      device,
      vk::DescriptorPoolCreateInfo(vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 1, sizes));
  descriptorSet = std::move(
      vk::raii::DescriptorSets(device, vk::DescriptorSetAllocateInfo(*descriptorPool, layouts))
          .front());
  std::vector<vk::DescriptorBufferInfo> infos;
  for (std::uint32_t b = sh::kTexelBindingCount; b < sh::kBindingCount; ++b) {
    infos.emplace_back(buffer(b).handle(), 0, VK_WHOLE_SIZE);
  }
  std::vector<vk::BufferView> texelViews;
  for (const auto& v : views) texelViews.push_back(*v);
  std::vector<vk::WriteDescriptorSet> writes;
  for (std::uint32_t b = 0; b < sh::kBindingCount; ++b) {
    if (b < sh::kTexelBindingCount)
      writes.emplace_back(*descriptorSet, b, 0, 1, vk::DescriptorType::eUniformTexelBuffer, nullptr,
                          nullptr, &texelViews[b]);
    else
      writes.emplace_back(*descriptorSet, b, 0, vk::DescriptorType::eStorageBuffer, nullptr,
                          infos[b - sh::kTexelBindingCount]);
  }
  device.updateDescriptorSets(writes, {});

  queries.emplace(context, kSlotCount);
  commandPool = vk::raii::CommandPool(device, vk::CommandPoolCreateInfo({}, context.queueFamily()));
  commands = vk::raii::CommandBuffers(
      device, vk::CommandBufferAllocateInfo(*commandPool, vk::CommandBufferLevel::ePrimary, 4));
  recordFits();
  fence = vk::raii::Fence(device, vk::FenceCreateInfo());
}

// Every fit's command buffer, again (none is pending: each fit waits for its own).
void GpuLocalStep::Impl::recordFits() {
  commandPool.reset();
  for (std::uint32_t parityOf = 0; parityOf < 2; ++parityOf)
    for (std::uint32_t energy = 0; energy < 2; ++energy)
      recordFit(commands[2 * parityOf + energy], energy == 1, parityOf);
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
                   vk::BufferCopy(0, 0, vertexCount * 16));
    memoryBarrier(cmd, Stage::eTransfer, Access::eTransferWrite, Stage::eComputeShader,
                  Access::eShaderRead);
  }
}

// `writes`: the quaternion half this fit writes (it reads the other).
void GpuLocalStep::Impl::recordFit(const vk::raii::CommandBuffer& cmd, bool energy,
                                   std::uint32_t writes) const {
  using Stage = vk::PipelineStageFlagBits;
  using Access = vk::AccessFlagBits;
  const auto n = static_cast<std::uint32_t>(vertexCount);
  const auto r = static_cast<std::uint32_t>(rotationCount);
  const sh::LocalStepPush push{.vertexCount = n,
                               .computeEnergy = energy ? 1u : 0u,
                               .smoothing = smoothing() ? 1u : 0u,
                               .readBase = writes == 1 ? 0 : r,
                               .writeBase = writes == 1 ? r : 0,
                               .rotationCount = r,
                               .pad1 = 0,
                               .pad2 = 0};
  const std::uint32_t groups = gpu::groupCount(vertexCount, sh::kLocalGroupSize);
  const std::uint32_t rotationGroups = gpu::groupCount(rotationCount, sh::kLocalGroupSize);
  cmd.begin(vk::CommandBufferBeginInfo());
  if (phaseTimings) queries->reset(cmd);
  if (phaseTimings) queries->write(cmd, kStart, Stage::eTopOfPipe);
  // Whatever earlier submissions did with these buffers (the last fit, the renderer's draws)
  // is finished and visible before this one touches them.
  recordPositionsUpload(cmd);
  if (phaseTimings) queries->write(cmd, kUploaded);
  // An empty fallback list: no groups yet, then 1, 1, and a count of 0.
  const std::uint32_t empty[] = {0, 1, 1, 0};
  cmd.updateBuffer<std::uint32_t>(buffer(sh::kBindFallbacks).handle(), 0, empty);
  memoryBarrier(cmd, Stage::eTransfer, Access::eTransferWrite, Stage::eComputeShader,
                Access::eShaderRead | Access::eShaderWrite);
  cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, *pipelineLayout, 0, *descriptorSet, {});
  cmd.pushConstants<sh::LocalStepPush>(*pipelineLayout, vk::ShaderStageFlagBits::eCompute, 0, push);
  cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *rotationsPipelines[0][energy ? 1 : 0]);
  cmd.dispatch(rotationGroups, 1, 1);
  memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite,
                Stage::eComputeShader | Stage::eDrawIndirect,
                Access::eShaderRead | Access::eShaderWrite | Access::eIndirectCommandRead);
  // The robust fit over the vertices the Newton steps left, as many groups as they fill.
  cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *rotationsPipelines[1][energy ? 1 : 0]);
  cmd.dispatchIndirect(buffer(sh::kBindFallbacks).handle(), 0);
  memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite, Stage::eComputeShader,
                Access::eShaderRead | Access::eShaderWrite);
  if (phaseTimings) queries->write(cmd, kRotated);
  cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *rhsPipelines[energy ? 1 : 0]);
  cmd.dispatch(groups, 1, 1);
  if (phaseTimings) queries->write(cmd, kRhsDone);
  if (readRhs) {
    memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite, Stage::eTransfer,
                  Access::eTransferRead);
    cmd.copyBuffer(buffer(sh::kBindRhs).handle(), readRhs->handle(),
                   vk::BufferCopy(0, 0, readRhs->size()));
    cmd.copyBuffer(buffer(sh::kBindLastQuaternions).handle(), readQuaternions->handle(),
                   vk::BufferCopy(push.writeBase * 16, 0, readQuaternions->size()));
    if (energy)
      cmd.copyBuffer(buffer(sh::kBindEnergy).handle(), readEnergy->handle(),
                     vk::BufferCopy(0, 0, readEnergy->size()));
    cmd.copyBuffer(buffer(sh::kBindFallbacks).handle(), readFallbacks->handle(),
                   vk::BufferCopy(0, 0, 16));
    memoryBarrier(cmd, Stage::eTransfer, Access::eTransferWrite, Stage::eHost, Access::eHostRead);
  } else {
    memoryBarrier(cmd, Stage::eComputeShader, Access::eShaderWrite, Stage::eHost,
                  Access::eHostRead);
  }
  if (phaseTimings) queries->write(cmd, kDownloaded);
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

// The results of the last fit: rhs, energy, or its quaternion half.
const float* GpuLocalStep::Impl::result(std::uint32_t binding) const {
  const bool quaternions = binding == sh::kBindQuaternions;
  const std::optional<Buffer>& copy = binding == sh::kBindRhs         ? readRhs
                                      : quaternions                   ? readQuaternions
                                      : binding == sh::kBindFallbacks ? readFallbacks
                                                                      : readEnergy;
  if (copy) return static_cast<const float*>(copy->mapped());
  if (!quaternions) return static_cast<const float*>(buffer(binding).mapped());
  // parity has flipped since: the last fit wrote the half it no longer names.
  const auto* base = static_cast<const float*>(buffer(sh::kBindLastQuaternions).mapped());
  return base + (parity == 0 ? 4 * rotationCount : 0);
}

GpuLocalStep::GpuLocalStep(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpuLocalStep::~GpuLocalStep() = default;

namespace {

// Tests make a device "lost" mid-run with it: after N fits, every fit throws as fit() does when
// the device is lost (vk::DeviceLostError from the submission or the fence).
constexpr const char* kFailAfterVariable = "ARAP_FAULT_GPU_FAIL_AFTER";

arap::Result<std::optional<std::uint64_t>> failAfterFromEnvironment() {
  const char* text = std::getenv(kFailAfterVariable);
  if (!text || !*text) return std::optional<std::uint64_t>();
  std::uint64_t n = 0;
  const char* end = text + std::strlen(text);
  const auto [last, ec] = std::from_chars(text, end, n);
  if (ec != std::errc() || last != end)
    return arap::makeError(std::string(kFailAfterVariable) + "='" + text +
                           "': expected a whole number of fits");
  return std::optional<std::uint64_t>(n);
}

arap::Result<std::unique_ptr<GpuLocalStep::Impl>> makeImpl(std::unique_ptr<gpu::Context> owned,
                                                           const gpu::Context& context,
                                                           const arap::ArapModel& model,
                                                           const gpu::DeviceMesh* mesh) {
  const std::size_t n = model.rest.vertexCount();
  if (n == 0) return arap::makeError("GPU local step: the mesh has no vertices");
  const std::size_t r = model.rotationCount();
  if (r == 0) return arap::makeError("GPU local step: the mesh has no elements");
  const auto& limits = context.properties().limits;
  const std::size_t largest = std::max(n * 12, r * 32);  // the rhs, both quaternion halves
  if (largest > limits.maxStorageBufferRange)
    return arap::makeError("GPU local step: the mesh needs a " + std::to_string(largest) +
                           "-byte storage buffer, over the device's limit of " +
                           std::to_string(limits.maxStorageBufferRange));
  const arap::ElementData& el = model.elements;
  const std::size_t texels =
      std::max({2 * r, n + 1, model.topology.neighbors.size(), model.topology.faceIds.size(),
                3 * model.rest.faceCount(), el.vertices.size(), el.weights.size(), el.ids.size()});
  if (texels > limits.maxTexelBufferElements)
    return arap::makeError("GPU local step: the mesh needs a texel buffer of " +
                           std::to_string(texels) + " elements, over the device's limit of " +
                           std::to_string(limits.maxTexelBufferElements));
  if (gpu::groupCount(std::max(n, r), sh::kLocalGroupSize) > limits.maxComputeWorkGroupCount[0])
    return arap::makeError("GPU local step: too many vertices or elements for one dispatch");
  assert(!mesh || (mesh->vertexCount() == n && &mesh->context() == &context));
  auto failAfter = failAfterFromEnvironment();
  if (!failAfter) return failAfter.error();
  auto impl = std::make_unique<GpuLocalStep::Impl>(std::move(owned), context, model, mesh);
  impl->vertexCount = n;
  impl->rotationCount = r;
  impl->failAfter = *failAfter;
  const arap::Positions& rest = model.rest.positions;
  impl->origin = 0.5 * (rest.colwise().minCoeff() + rest.colwise().maxCoeff()).transpose();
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
                                                                 const arap::ArapModel& model,
                                                                 const gpu::DeviceMesh* mesh) {
  auto impl = makeImpl(nullptr, context, model, mesh);
  if (!impl) return impl.error();
  return std::unique_ptr<GpuLocalStep>(new GpuLocalStep(std::move(impl.value())));
}

arap::Result<std::unique_ptr<GpuLocalStep>> GpuLocalStep::create(
    std::unique_ptr<gpu::Context> context, const arap::ArapModel& model) {
  assert(context);
  const gpu::Context& ref = *context;
  auto impl = makeImpl(std::move(context), ref, model, nullptr);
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
  if (m.failAfter && m.fits >= *m.failAfter)  // and so on: a lost device stays lost
    throw vk::DeviceLostError("fault injected by " + std::string(kFailAfterVariable) + "=" +
                              std::to_string(*m.failAfter));
  ++m.fits;
  const auto start = std::chrono::steady_clock::now();
  GpuLocalStepTimings t;

  gpu::toDeviceFloats(current, m.origin, m.positionsTarget(), 4);
  t.convertInMs = msSince(start);

  m.submitAndWait(m.commands[2 * m.parity + (out.energy ? 1 : 0)]);
  m.parity ^= 1u;  // this fit's rotations are the next one's warm start and sr_arap's R_j
  if (m.phaseTimings) {
    const auto ms = m.queries->readMilliseconds();
    t.gpuMs = ms[kDownloaded] - ms[kStart];
    t.uploadMs = ms[kUploaded] - ms[kStart];
    t.rotationsMs = ms[kRotated] - ms[kUploaded];
    t.rhsMs = ms[kRhsDone] - ms[kRotated];
    t.downloadMs = ms[kDownloaded] - ms[kRhsDone];
  }

  t.fallbackVertices = reinterpret_cast<const std::uint32_t*>(m.result(sh::kBindFallbacks))[3];

  const auto convertStart = std::chrono::steady_clock::now();
  if (out.rhs) {
    out.rhs->resize(static_cast<Eigen::Index>(n), 3);
    toDouble(m.result(sh::kBindRhs), {out.rhs->data(), n * 3});
  }
  const std::size_t rotations = m.rotationCount;
  if (out.rotations) {
    out.rotations->resize(static_cast<Eigen::Index>(rotations), 9);
    const float* q = m.result(sh::kBindQuaternions);
    for (std::size_t i = 0; i < rotations; ++i) {
      // (x, y, z, w) as stored; normalised again in double.
      const Eigen::Quaterniond r =
          Eigen::Quaterniond(q[4 * i + 3], q[4 * i], q[4 * i + 1], q[4 * i + 2]).normalized();
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(out.rotations->row(i).data()) =
          r.toRotationMatrix();
    }
  }
  if (out.energy) {
    // Summed in double: the per-vertex (per-element) terms are float, their total should not
    // lose more.
    const float* e = m.result(sh::kBindEnergy);
    double sum = 0;
    for (std::size_t i = 0; i < rotations; ++i) sum += e[i];
    *out.energy = sum;
  }
  t.convertOutMs = msSince(convertStart);
  t.totalMs = msSince(start);
  m.timings = t;
}

const GpuLocalStepTimings& GpuLocalStep::lastTimings() const {
  return impl_->timings;
}
void GpuLocalStep::setPhaseTimings(bool on) {
  if (on == impl_->phaseTimings) return;
  impl_->phaseTimings = on;
  impl_->recordFits();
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

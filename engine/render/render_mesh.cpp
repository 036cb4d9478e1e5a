#include "engine/render/render_mesh.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cassert>
#include <stdexcept>
#include <vector>

#include "arap/topology.hpp"
#include "engine/gpu/device_mesh.hpp"
#include "engine/render/render_internal.hpp"
#include "render_shared.h"

namespace engine::render {

namespace {

using BufferUsage = vk::BufferUsageFlagBits;

static_assert(std::uint32_t(VertexFlag::Free) == shader::kFlagFree &&
              std::uint32_t(VertexFlag::Fixed) == shader::kFlagFixed &&
              std::uint32_t(VertexFlag::Handle) == shader::kFlagHandle &&
              std::uint32_t(VertexFlag::Region) == shader::kFlagRegion);
static_assert(sizeof(VertexFlag) == sizeof(std::uint32_t));

// Sets of the normals shader a mesh can hold, one per buffer of its positions ring.
constexpr std::uint32_t kMaxPositionSources = 8;

template <class T>
gpu::Buffer makeFilled(const gpu::Context& context, const std::vector<T>& data,
                       vk::BufferUsageFlags usage, gpu::MemoryIntent intent) {
  gpu::Buffer buffer(context, std::max<vk::DeviceSize>(data.size() * sizeof(T), 4), usage, intent);
  if (!data.empty()) buffer.upload(context, std::span<const T>(data));
  return buffer;
}

std::vector<float> toFloats(const arap::Positions& p, const Eigen::Vector3d& origin) {
  std::vector<float> out(std::size_t(p.rows()) * 3);
  gpu::toDeviceFloats(p, origin, out.data());
  return out;
}

}  // namespace

RenderMesh::Impl::Impl(const Renderer& r, const arap::Mesh& rest)
    : context(r.context()),
      renderer(r.impl()),
      vertexCount(std::uint32_t(rest.vertexCount())),
      triangleCount(std::uint32_t(rest.faceCount())),
      restBounds(boundsOf(rest.positions)),
      ownedMesh(std::make_unique<gpu::DeviceMesh>(
          context, rest, arap::buildTopology(rest.vertexCount(), rest.triangles))),
      mesh(*ownedMesh),
      triangles(mesh.triangles()),
      normals(mesh.normals()),
      flags(context, std::max<vk::DeviceSize>(4 * vk::DeviceSize(vertexCount), 4),
            BufferUsage::eVertexBuffer, mesh.positionBuffers()),
      restPositions(makeFilled(context, toFloats(rest.positions, mesh.origin()),
                               BufferUsage::eVertexBuffer, gpu::MemoryIntent::DeviceLocal)),
      edges(context, 4, BufferUsage::eIndexBuffer, gpu::MemoryIntent::DeviceLocal) {
  assert(mesh.vertexCount() == vertexCount && mesh.triangleCount() == triangleCount);
  // Every vertex free (shader::kFlagFree is 0).
  std::fill_n(static_cast<std::uint32_t*>(flags.write()), vertexCount, shader::kFlagFree);
  // Unique undirected edges for the wireframe.
  std::vector<std::uint64_t> keys;
  keys.reserve(std::size_t(triangleCount) * 3);
  for (Eigen::Index f = 0; f < rest.triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = rest.triangles(f, k);
      const std::uint64_t b = rest.triangles(f, (k + 1) % 3);
      keys.push_back(std::min(a, b) << 32 | std::max(a, b));
    }
  std::sort(keys.begin(), keys.end());
  closed = !keys.empty();
  for (std::size_t i = 0; i < keys.size() && closed;) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    closed = j - i == 2;
    i = j;
  }
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  if (closed) {
    double volume = 0;  // six times the signed volume, Σ a · (b × c)
    for (Eigen::Index f = 0; f < rest.triangles.rows(); ++f) {
      const Eigen::Vector3d a = rest.positions.row(rest.triangles(f, 0));
      const Eigen::Vector3d b = rest.positions.row(rest.triangles(f, 1));
      const Eigen::Vector3d c = rest.positions.row(rest.triangles(f, 2));
      volume += a.dot(b.cross(c));
    }
    inward = volume < 0;
  }
  std::vector<std::uint32_t> pairs;
  pairs.reserve(keys.size() * 2);
  for (std::uint64_t key : keys) {
    pairs.push_back(std::uint32_t(key >> 32));
    pairs.push_back(std::uint32_t(key & 0xffffffffu));
  }
  edgeCount = std::uint32_t(keys.size());
  edges = makeFilled(context, pairs, BufferUsage::eIndexBuffer, gpu::MemoryIntent::DeviceLocal);

  // Texel views where every array of the normals pass fits one.
  const std::uint64_t texels = std::max<std::uint64_t>(
      {3 * std::uint64_t(vertexCount), 3 * std::uint64_t(triangleCount), vertexCount + 1});
  texelNormals =
      renderer.options.texelNormals && texels <= context.properties().limits.maxTexelBufferElements;
  const auto& device = context.device();
  if (texelNormals) {
    const auto view = [&](const gpu::Buffer& buffer) {
      return vk::raii::BufferView(
          device,
          vk::BufferViewCreateInfo({}, buffer.handle(), vk::Format::eR32Uint, 0, VK_WHOLE_SIZE));
    };
    trianglesView = view(triangles);
    faceOffsetsView = view(mesh.faceOffsets());
    faceIdsView = view(mesh.faceIds());
  }
  const std::array sizes{
      vk::DescriptorPoolSize(vk::DescriptorType::eStorageBuffer, 5 * kMaxPositionSources),
      vk::DescriptorPoolSize(vk::DescriptorType::eUniformTexelBuffer, 4 * kMaxPositionSources)};
  pool = vk::raii::DescriptorPool(
      device, vk::DescriptorPoolCreateInfo(vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet,
                                           kMaxPositionSources, sizes));
}

vk::DescriptorSet RenderMesh::Impl::normalsSet(vk::Buffer source) {
  for (const auto& known : sets)
    if (known.buffer == source) return *known.set;
  if (sets.size() == kMaxPositionSources) throw std::runtime_error("too many position buffers");
  const auto& device = context.device();
  const vk::DescriptorSetLayout layout = *normalsPass().setLayout;
  auto allocated = vk::raii::DescriptorSets(device, vk::DescriptorSetAllocateInfo(*pool, layout));
  PositionsSource added{source, nullptr, std::move(allocated[0])};
  const vk::DescriptorBufferInfo out(normals.handle(), 0, VK_WHOLE_SIZE);
  std::vector<vk::WriteDescriptorSet> writes;
  writes.emplace_back(*added.set, shader::kNormalsOut, 0, vk::DescriptorType::eStorageBuffer,
                      nullptr, out);
  const vk::DeviceSize positionBytes = 12 * vk::DeviceSize(vertexCount);
  std::array<vk::BufferView, 4> views;
  std::array<vk::DescriptorBufferInfo, 4> infos;
  if (texelNormals) {
    added.view = vk::raii::BufferView(
        device, vk::BufferViewCreateInfo({}, source, vk::Format::eR32Sfloat, 0, positionBytes));
    views = {*added.view, *trianglesView, *faceOffsetsView, *faceIdsView};
    for (std::uint32_t i = 0; i < 4; ++i)
      writes.emplace_back(*added.set, i, 0, 1, vk::DescriptorType::eUniformTexelBuffer, nullptr,
                          nullptr, &views[i]);
  } else {
    infos = {vk::DescriptorBufferInfo(source, 0, positionBytes),
             vk::DescriptorBufferInfo(triangles.handle(), 0, VK_WHOLE_SIZE),
             vk::DescriptorBufferInfo(mesh.faceOffsets().handle(), 0, VK_WHOLE_SIZE),
             vk::DescriptorBufferInfo(mesh.faceIds().handle(), 0, VK_WHOLE_SIZE)};
    for (std::uint32_t i = 0; i < 4; ++i)
      writes.emplace_back(*added.set, i, 0, vk::DescriptorType::eStorageBuffer, nullptr, infos[i]);
  }
  device.updateDescriptorSets(writes, {});
  const vk::DescriptorSet handle = *added.set;
  sets.push_back(std::move(added));
  return handle;
}

RenderMesh::RenderMesh(const Renderer& renderer, const arap::Mesh& rest)
    : impl_(std::make_unique<Impl>(renderer, rest)) {}

RenderMesh::~RenderMesh() = default;

void RenderMesh::setPositions(const arap::Positions& positions) {
  assert(std::uint32_t(positions.rows()) == impl_->vertexCount);
  impl_->mesh.publish(positions);
}

gpu::DeviceMesh& RenderMesh::deviceMesh() const {
  return impl_->mesh;
}

void RenderMesh::setFlags(std::span<const VertexFlag> flags) {
  assert(flags.size() == impl_->vertexCount);
  std::copy(flags.begin(), flags.end(), static_cast<VertexFlag*>(impl_->flags.write()));
}

std::uint32_t RenderMesh::vertexCount() const {
  return impl_->vertexCount;
}
std::uint32_t RenderMesh::triangleCount() const {
  return impl_->triangleCount;
}
const Bounds& RenderMesh::restBounds() const {
  return impl_->restBounds;
}

}  // namespace engine::render

#include "engine/gpu/device_mesh.hpp"

#include <algorithm>
#include <cassert>
#include <span>

#include "engine/gpu/buffer.hpp"
#include "engine/gpu/context.hpp"

namespace engine::gpu {

void toDeviceFloats(const arap::Positions& positions, const Eigen::Vector3d& origin, float* out,
                    int stride) {
  assert(stride == 3 || stride == 4);
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    float* o = out + stride * i;
    for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(positions(i, c) - origin[c]);
    if (stride == 4) o[3] = 0.0f;
  }
}

namespace {

using Usage = vk::BufferUsageFlagBits;

template <class T>
Buffer filled(const Context& context, std::span<const T> data, vk::BufferUsageFlags usage) {
  // Never empty: Vulkan wants a non-zero size, and a texel view at least one texel.
  Buffer buffer(context, std::max<vk::DeviceSize>(data.size_bytes(), 16), usage,
                MemoryIntent::DeviceLocal);
  if (!data.empty()) buffer.upload(context, data);
  return buffer;
}

}  // namespace

struct DeviceMesh::Impl {
  Impl(const Context& c, const arap::Mesh& rest, const arap::Topology& topology,
       const Eigen::Vector3d& o, std::uint32_t positionBuffers)
      : context(c),
        origin(o),
        vertexCount(static_cast<std::uint32_t>(rest.vertexCount())),
        triangleCount(static_cast<std::uint32_t>(rest.faceCount())),
        triangles(
            filled(c, std::span<const std::uint32_t>(rest.triangles.data(), rest.triangles.size()),
                   Usage::eIndexBuffer | Usage::eStorageBuffer | Usage::eUniformTexelBuffer)),
        faceOffsets(filled(c, std::span<const std::uint32_t>(topology.faceOffsets),
                           Usage::eStorageBuffer | Usage::eUniformTexelBuffer)),
        faceIds(filled(c, std::span<const std::uint32_t>(topology.faceIds),
                       Usage::eStorageBuffer | Usage::eUniformTexelBuffer)),
        // Written by the CPU at every publish: host-visible memory, read by the vertex stage.
        positions(c, std::max<vk::DeviceSize>(12 * vk::DeviceSize(vertexCount), 16),
                  Usage::eVertexBuffer | Usage::eStorageBuffer | Usage::eUniformTexelBuffer,
                  positionBuffers),
        normals(c, std::max<vk::DeviceSize>(12 * vk::DeviceSize(vertexCount), 16),
                Usage::eVertexBuffer | Usage::eStorageBuffer, MemoryIntent::DeviceLocal) {
    assert(topology.faceOffsets.size() == vertexCount + 1);
  }

  const Context& context;
  Eigen::Vector3d origin;
  std::uint32_t vertexCount = 0;
  std::uint32_t triangleCount = 0;
  Buffer triangles;
  Buffer faceOffsets;
  Buffer faceIds;
  UploadRing positions;
  Buffer normals;
  std::uint64_t version = 0;  // publishes so far
};

DeviceMesh::DeviceMesh(const Context& context, const arap::Mesh& rest,
                       const arap::Topology& topology, const Eigen::Vector3d& origin,
                       std::uint32_t positionBuffers)
    : impl_(std::make_unique<Impl>(context, rest, topology, origin, positionBuffers)) {
  publish(rest.positions);
}

DeviceMesh::~DeviceMesh() = default;

void DeviceMesh::publish(const arap::Positions& positions) {
  Impl& m = *impl_;
  assert(static_cast<std::uint32_t>(positions.rows()) == m.vertexCount);
  toDeviceFloats(positions, m.origin, static_cast<float*>(m.positions.write()));
  ++m.version;
}

std::uint64_t DeviceMesh::version() const {
  return impl_->version;
}

const Buffer& DeviceMesh::positionsForFrame() {
  return impl_->positions.forFrame();
}
const Buffer& DeviceMesh::positions() const {
  return impl_->positions.newest();
}
const Buffer& DeviceMesh::positionBuffer(std::uint32_t i) const {
  assert(i < impl_->positions.count());
  return impl_->positions.at(i);
}
std::uint32_t DeviceMesh::positionBuffers() const {
  return impl_->positions.count();
}
const Buffer& DeviceMesh::normals() const {
  return impl_->normals;
}
const Buffer& DeviceMesh::triangles() const {
  return impl_->triangles;
}
const Buffer& DeviceMesh::faceOffsets() const {
  return impl_->faceOffsets;
}
const Buffer& DeviceMesh::faceIds() const {
  return impl_->faceIds;
}
std::uint32_t DeviceMesh::vertexCount() const {
  return impl_->vertexCount;
}
std::uint32_t DeviceMesh::triangleCount() const {
  return impl_->triangleCount;
}
const Eigen::Vector3d& DeviceMesh::origin() const {
  return impl_->origin;
}
const Context& DeviceMesh::context() const {
  return impl_->context;
}

}  // namespace engine::gpu

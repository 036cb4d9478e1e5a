#pragma once
// The one owner of a mesh on the device: its positions, triangles, vertex → face lists and
// normals. The renderer draws from it and the GPU local step reads its triangles and face lists;
// both borrow it. Positions change only when the caller publishes them, into a ring of
// buffers so that frames in flight keep the pose they were recorded with.
#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "arap/mesh.hpp"
#include "arap/topology.hpp"

namespace engine::gpu {

class Buffer;
class Context;

/// The one place where CPU positions (double) become shader floats: row i of `positions`
/// (#V by 3) minus `origin` goes to out[stride·i .. stride·i + 2], the difference taken in
/// double so that a mesh far from zero keeps its float precision; a 4th float (stride 4) is 0.
void toDeviceFloats(const arap::Positions& positions, const Eigen::Vector3d& origin, float* out,
                    int stride = 3);

/// Position buffers a device mesh keeps by default: one per frame a renderer keeps in flight.
inline constexpr std::uint32_t kPositionBuffers = 2;

class DeviceMesh {
 public:
  /// Uploads the triangles and the face lists of `topology` (built from `rest`); the positions
  /// start at the rest pose. Published positions are stored relative to `origin`, in a ring of
  /// `positionBuffers` host-visible buffers (UploadRing). Throws vk::SystemError or
  /// std::runtime_error when the device refuses the buffers.
  DeviceMesh(const Context& context, const arap::Mesh& rest, const arap::Topology& topology,
             const Eigen::Vector3d& origin = Eigen::Vector3d::Zero(),
             std::uint32_t positionBuffers = kPositionBuffers);
  ~DeviceMesh();
  DeviceMesh(const DeviceMesh&) = delete;
  DeviceMesh& operator=(const DeviceMesh&) = delete;

  /// Converts `positions` (#V by 3) and writes them into a positions buffer (host-visible
  /// memory: a plain write, nothing submitted): the newest one while no frame has taken it, else
  /// the next in the ring, so that a frame still in flight keeps reading the pose it was
  /// recorded with. The caller's thread rules: one thread publishes (the one that renders), and
  /// with as many frames in flight as positionBuffers, it publishes only after waiting for the
  /// fence of the frame about to be recorded.
  void publish(const arap::Positions& positions);
  /// Counts the publishes: what was drawn from one version needs no new normals.
  std::uint64_t version() const;

  /// The newest positions, #V × 3 floats relative to origin(), marked as read by the frame
  /// being recorded (the next publish writes another buffer); vertex-buffer, storage and
  /// uniform-texel usage.
  const Buffer& positionsForFrame();
  /// The newest positions without taking them (for reading back, or work that waits for itself).
  const Buffer& positions() const;
  /// Buffer `i` of the positions ring (i < positionBuffers()), whatever it holds.
  const Buffer& positionBuffer(std::uint32_t i) const;
  std::uint32_t positionBuffers() const;
  /// #V × 3 floats of unit normals; vertex-buffer and storage usage (the renderer writes them).
  const Buffer& normals() const;
  /// #F × 3 uint32 corner indices; index, storage and uniform-texel usage.
  const Buffer& triangles() const;
  /// Faces around vertex i: faceIds()[faceOffsets()[i] .. faceOffsets()[i + 1]), uint32,
  /// storage and uniform-texel usage (arap::Topology's arrays).
  const Buffer& faceOffsets() const;
  const Buffer& faceIds() const;

  std::uint32_t vertexCount() const;
  std::uint32_t triangleCount() const;
  const Eigen::Vector3d& origin() const;
  const Context& context() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace engine::gpu

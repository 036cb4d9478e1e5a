#pragma once
// One mesh as the renderer draws it: a gpu::DeviceMesh of its own (positions, triangles, face
// lists and normals, which a GPU local step may borrow), and what only drawing needs: per-vertex
// flags and the rest pose with its edges (wireframe).
#include <cstdint>
#include <memory>
#include <span>

#include <vulkan/vulkan_raii.hpp>

#include "arap/mesh.hpp"
#include "engine/render/camera.hpp"

namespace engine::gpu {
class DeviceMesh;
}

namespace engine::render {

class Renderer;

/// What a vertex is in the current edit; one uint32 per vertex on the GPU (shader::kFlag*).
enum class VertexFlag : std::uint32_t { Free = 0, Fixed = 1, Handle = 2, Region = 3 };

class RenderMesh {
 public:
  /// With a device mesh of its own, made from `rest`: the positions start at the rest pose and
  /// every flag at kFlagFree. The mesh must be valid (indices in range).
  RenderMesh(const Renderer& renderer, const arap::Mesh& rest);
  ~RenderMesh();
  RenderMesh(const RenderMesh&) = delete;
  RenderMesh& operator=(const RenderMesh&) = delete;

  /// Publishes #V by 3 positions into the device mesh (gpu::DeviceMesh::publish, whose rules
  /// apply: a ring of buffers, one per frame in flight; publish after waiting for the fence of
  /// the frame about to be recorded) and draws them from the next frame recorded.
  void setPositions(const arap::Positions& positions);
  /// The device mesh drawn (e.g. for a GPU local step to borrow).
  gpu::DeviceMesh& deviceMesh() const;
  /// #V flags; drawn as clay (free), blue (fixed), orange (handle), green (region). Written
  /// into a ring as the positions are, under the same rule.
  void setFlags(std::span<const VertexFlag> flags);

  std::uint32_t vertexCount() const;
  std::uint32_t triangleCount() const;
  const Bounds& restBounds() const;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace engine::render

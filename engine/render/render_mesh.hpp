#pragma once
// The GPU side of one mesh as the renderer draws it: triangles, the vertex → face lists the
// normals shader walks, per-vertex flags, normals, the rest pose and its edges (wireframe), and
// its own positions buffer for the CPU path.
#include <cstdint>
#include <memory>
#include <span>

#include <vulkan/vulkan_raii.hpp>

#include "arap/mesh.hpp"
#include "engine/render/camera.hpp"

namespace engine::render {

class Renderer;

/// What a vertex is in the current edit; one uint32 per vertex on the GPU (shader::kFlag*).
enum class VertexFlag : std::uint32_t { Free = 0, Fixed = 1, Handle = 2, Region = 3 };

class RenderMesh {
 public:
  /// Uploads the topology and the rest pose; the positions start at the rest pose and every
  /// flag at kFlagFree. The mesh must be valid (indices in range).
  RenderMesh(const Renderer& renderer, const arap::Mesh& rest);
  ~RenderMesh();
  RenderMesh(const RenderMesh&) = delete;
  RenderMesh& operator=(const RenderMesh&) = delete;

  /// CPU path: converts #V by 3 doubles to floats into the mesh's own positions buffer and
  /// draws from it. Host writes: no frame that reads the buffer may be in flight.
  void setPositions(const arap::Positions& positions);
  /// GPU path: draws from `buffer` (#V × 3 floats, tightly packed, with vertex-buffer and
  /// storage-buffer usage; e.g. the GPU local step's positions) without copying. A null handle
  /// goes back to the mesh's own buffer.
  void usePositionsBuffer(vk::Buffer buffer);
  /// #V flags; drawn as clay (free), blue (fixed), orange (handle), green (region).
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

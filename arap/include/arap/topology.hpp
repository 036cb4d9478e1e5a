#pragma once
// Connectivity built once per mesh, as CSR arrays (the layout the compute shaders read).
#include <cstdint>
#include <vector>

#include "arap/mesh.hpp"

namespace arap {

struct Topology {
  // One-rings: neighbours of vertex i are neighbors[offsets[i] .. offsets[i+1]), sorted.
  std::vector<std::uint32_t> offsets;    // #V + 1
  std::vector<std::uint32_t> neighbors;  // offsets[#V]
  // For each one-ring entry (i, j): the entry index of (j, i). Lets symmetric per-edge data be
  // read from either end.
  std::vector<std::uint32_t> reverse;  // offsets[#V]
  // Faces around a vertex: faces incident to i are faceIds[faceOffsets[i] .. faceOffsets[i+1]).
  // For a volume these are its boundary triangles (what the renderer's normals read).
  std::vector<std::uint32_t> faceOffsets;  // #V + 1
  std::vector<std::uint32_t> faceIds;      // 3 #F
  // Connected components through edges; an isolated vertex is its own component.
  std::vector<std::uint32_t> component;  // #V
  std::uint32_t componentCount = 0;

  std::size_t vertexCount() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::uint32_t degree(std::uint32_t i) const { return offsets[i + 1] - offsets[i]; }
  /// Entry index of neighbour j in i's one-ring, or UINT32_MAX when j is not a neighbour.
  std::uint32_t find(std::uint32_t i, std::uint32_t j) const;
};

/// Builds the CSR arrays. Triangles must index vertices below `vertexCount`.
Topology buildTopology(std::size_t vertexCount, const Triangles& triangles);
/// For a volume: one-rings (and components) from the tetrahedra's edges, faces from `triangles`
/// (its boundary surface). With no tetrahedra, the same as above.
Topology buildTopology(std::size_t vertexCount, const Triangles& triangles,
                       const Tetrahedra& tetrahedra);

}  // namespace arap

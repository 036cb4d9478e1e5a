#pragma once
// Validation report of `arap check MESH`: what a user needs to know before deforming a mesh.
#include <cstddef>
#include <optional>
#include <string>

#include "arap/mesh.hpp"

namespace arap {

struct MeshReport {
  std::size_t vertices = 0;
  std::size_t faces = 0;
  std::size_t edges = 0;
  std::size_t components = 0;  // connected through faces; isolated vertices not counted
  std::size_t boundaryLoops = 0;
  std::size_t boundaryEdges = 0;
  std::size_t nonManifoldEdges = 0;      // edges shared by more than two faces
  std::size_t nonManifoldVertices = 0;   // vertices whose faces form more than one fan
  std::size_t degenerateFaces = 0;       // zero area (including repeated indices)
  std::size_t unreferencedVertices = 0;  // in no face (and, in a volume, in no tetrahedron)
  std::size_t negativeCotanEdges = 0;    // w_ij = ½(cot α + cot β) < 0, one term on a boundary
  std::size_t obtuseTriangles = 0;       // an angle above 90° (degenerate faces not counted)
  std::size_t duplicateFaces = 0;        // faces on the same three vertices as an earlier face
  std::size_t sameDirectionEdges = 0;    // directed edges a->b that more than one face runs along
  std::optional<std::size_t> genus;      // summed over components; none where non-manifold

  // A volume's figures (all zero for a surface, and then left out of the report). The figures
  // above but the unreferenced vertices are then those of its boundary surface: non-manifold
  // edges or vertices there mean a non-manifold boundary.
  std::size_t tets = 0;
  std::size_t interiorVertices = 0;  // in a tetrahedron, not on the boundary surface
  std::size_t invertedTets = 0;      // negative signed volume (and not degenerate)
  std::size_t degenerateTets = 0;    // |volume| ≤ 1e-12 × (longest edge)³, or a repeated corner
  std::size_t boundaryFaces = 0;     // faces of exactly one tetrahedron
  std::size_t nonManifoldFaces = 0;  // faces shared by more than two tetrahedra
  bool manifoldBoundary() const { return nonManifoldEdges == 0 && nonManifoldVertices == 0; }
};

MeshReport checkMesh(const Mesh& mesh);

/// The report as a JSON object (keys in snake_case).
std::string toJson(const MeshReport& report);
/// The report as human-readable lines.
std::string toText(const MeshReport& report);

}  // namespace arap

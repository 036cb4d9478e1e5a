// Bindings, push constants and workgroup size shared by the local-step shaders and C++.
// Every buffer is a flat array of 32-bit scalars (std430, no mat3 padding):
//   positions, rest, rhs, normals: #V × 3 floats; rotations: #V × 9 floats, R(r, c) at 3r + c;
//   one-rings: CSR offsets[#V + 1], neighbors[], weights[] aligned with neighbors;
//   faces around a vertex: CSR faceOffsets[#V + 1], faceIds[]; triangles: #F × 3 uints;
//   corner weights: #F × 3 floats, c^f of the edge opposite corner k at 3f + k.
#ifndef ARAP_SHARED_H
#define ARAP_SHARED_H

#ifdef __cplusplus
#include <cstdint>
namespace engine::gpu::shader {
using uint = std::uint32_t;
#define ARAP_CONST(type, name, value) inline constexpr type name = value
#else
#define ARAP_CONST(type, name, value) const type name = value
#endif

ARAP_CONST(uint, kLocalGroupSize, 64u);

ARAP_CONST(uint, kBindOffsets, 0u);
ARAP_CONST(uint, kBindNeighbors, 1u);
ARAP_CONST(uint, kBindEdgeWeights, 2u);
ARAP_CONST(uint, kBindRest, 3u);
ARAP_CONST(uint, kBindPositions, 4u);
ARAP_CONST(uint, kBindRotations, 5u);
ARAP_CONST(uint, kBindRhs, 6u);
ARAP_CONST(uint, kBindEnergy, 7u);  // #V floats: vertex i's term of the energy
ARAP_CONST(uint, kBindFaceOffsets, 8u);
ARAP_CONST(uint, kBindFaceIds, 9u);
ARAP_CONST(uint, kBindTriangles, 10u);
ARAP_CONST(uint, kBindCornerWeights, 11u);
ARAP_CONST(uint, kBindNormals, 12u);
ARAP_CONST(uint, kBindingCount, 13u);

struct LocalStepPush {
  uint vertexCount;
  uint computeEnergy;  // 0 or 1: write the per-vertex energy in the rotation pass
  uint pad0;
  uint pad1;
};

#ifdef __cplusplus
}  // namespace engine::gpu::shader
#endif
#undef ARAP_CONST
#endif

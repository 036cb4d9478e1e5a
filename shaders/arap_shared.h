// Bindings, push constants and workgroup size shared by the local-step shaders and C++.
// Inputs are uniform texel buffers: llvmpipe fetches a texel for every invocation of a SIMD row
// at once, where a storage-buffer load with a different address per invocation becomes a loop
// with a branch per invocation and per component (several times slower; the gathers are most
// of this step's cost). Outputs are storage buffers of 32-bit scalars or vec4s (std430).
//   positions, rest: #V vec4 (x, y, z, 0) relative to the step's origin;
//   one-rings: CSR offsets[#V + 1], neighbors[] (uint); for the elements energy, offsets are
//     the elements around each vertex instead (ArapModel::elements.offsets);
//   fit entries: vec4 per one-ring entry (i, j): (e, w), A_i = Σ_j w (q_j − q_i) eᵀ, with
//     e = p_j − p_i and w = w_ij for spokes and sr_arap, and e = m_ij, w = 1 for spokes and rims
//     (its rim edges regrouped by the neighbour they involve, see gpu_local_step.cpp); for the
//     elements energy, vec4 per element edge (p_a − p_b, c^t_ab) in local edge order;
//   rhs entries: vec4 per one-ring entry, (g_ij, j as float bits); self terms: vec4 per vertex,
//     (c_i, s_i): b_i = R_i c_i + Σ_j R_j g_ij for every vertex energy, s_i sr_arap's smoothing
//     weight; for the elements energy, vec4 per (vertex i, element t ∋ i) in the order of
//     elements.ids, (v_it, t as float bits): b_i = Σ_t R_t v_it;
//   element corners: #E × corners uints (tetrahedra 4, triangles 3);
//   quaternions: 2 × #R vec4 (x, y, z, w), w the scalar part, #R the rotation count (#V, or #E
//     for the elements energy); the rotations of the last fit and those being fitted, in
//     alternating halves (push constants say which);
//   faces around a vertex: CSR faceOffsets[#V + 1], faceIds[]; triangles: #F × 3 uints;
//   corner weights: #F × 3 floats, c^f of the edge opposite corner k at 3f + k;
//   rhs: #V × 3 floats;
//   energy: #R floats, each rotation's term;
//   fallbacks: uint groups, 1, 1, count, then count vertex (or element) ids.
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

// llvmpipe runs 8 invocations per SIMD row (256-bit AVX2); 64 keeps a group to a few rows
// while leaving its scheduler enough groups to spread over the cores.
ARAP_CONST(uint, kLocalGroupSize, 64u);

// Uniform texel buffers, bindings 0 .. kTexelBindingCount − 1.
ARAP_CONST(uint, kBindOffsets, 0u);
ARAP_CONST(uint, kBindNeighbors, 1u);
ARAP_CONST(uint, kBindFitEntries, 2u);
ARAP_CONST(uint, kBindRhsEntries, 3u);
ARAP_CONST(uint, kBindSelfTerms, 4u);
ARAP_CONST(uint, kBindPositions, 5u);
ARAP_CONST(uint, kBindLastQuaternions, 6u);  // a texel view of the quaternions buffer
ARAP_CONST(uint, kBindRest, 7u);
ARAP_CONST(uint, kBindFaceOffsets, 8u);
ARAP_CONST(uint, kBindFaceIds, 9u);
ARAP_CONST(uint, kBindTriangles, 10u);
ARAP_CONST(uint, kBindCornerWeights, 11u);
ARAP_CONST(uint, kBindElementCorners, 12u);
ARAP_CONST(uint, kTexelBindingCount, 13u);
// Storage buffers.
ARAP_CONST(uint, kBindQuaternions, 13u);
ARAP_CONST(uint, kBindRhs, 14u);
ARAP_CONST(uint, kBindEnergy, 15u);  // #R floats: rotation r's term of the energy
// The vertices (elements) whose Newton steps did not settle: a VkDispatchIndirectCommand (one
// group per kLocalGroupSize of them), their count, then their ids. The robust fit runs on them
// alone.
ARAP_CONST(uint, kBindFallbacks, 16u);
ARAP_CONST(uint, kBindingCount, 17u);

struct LocalStepPush {
  uint vertexCount;
  uint computeEnergy;  // 0 or 1: write the per-vertex energy
  uint smoothing;      // 0 or 1: sr_arap, the covariance gains s_i Σ_j R_jᵀ (last fit's R_j)
  uint readBase;       // first quaternion of the last fit's rotations: 0 or #R
  uint writeBase;      // first quaternion this fit writes: #R or 0
  uint rotationCount;  // #R: #V, or #E for the elements energy
  uint pad1;
  uint pad2;
};

#ifdef __cplusplus
}  // namespace engine::gpu::shader
#endif
#undef ARAP_CONST
#endif

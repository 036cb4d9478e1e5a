#version 450
// Spokes and rims (Chao et al. 2010): S_i sums c^f_ab (p_a − p_b)(p'_a − p'_b)ᵀ over every
// edge ab of every face f around i. Writing p'_a − p'_b = (p'_a − p'_i) − (p'_b − p'_i) turns it
// into a sum over the one-ring, A_i = S_iᵀ = Σ_j (p'_j − p'_i) m_ijᵀ, with the m_ij made on the
// host (gpu_local_step.cpp). R_i is its closest rotation, warm-started from the last one; with
// kEnergy, E_i sums c^f_ab ‖(p'_a − p'_b) − R_i (p_a − p_b)‖² over the same edges.
#include "arap_local.glsl"

layout(binding = kBindFitEntries) uniform samplerBuffer fitEntries;
layout(binding = kBindRest) uniform samplerBuffer rest;
layout(binding = kBindFaceOffsets) uniform usamplerBuffer faceOffsets;
layout(binding = kBindFaceIds) uniform usamplerBuffer faceIds;
layout(binding = kBindTriangles) uniform usamplerBuffer triangles;
layout(binding = kBindCornerWeights) uniform samplerBuffer cornerWeights;
layout(std430, binding = kBindQuaternions) writeonly buffer Quaternions { vec4 quaternions[]; };
layout(std430, binding = kBindEnergy) writeonly buffer Energy { float energy[]; };

vec3 restAt(uint i) { return texelFetch(rest, int(i)).xyz; }
uint corner(uint f, uint c) { return texelFetch(triangles, int(3 * f + c)).x; }
float weight(uint f, uint c) { return texelFetch(cornerWeights, int(3 * f + c)).x; }

void main() {
  uint i;
  if (!fittedRotation(i)) return;
  vec3 qi = positionAt(i);
  mat3 a = mat3(0.0);
  for (uint k = offsetAt(i); k < offsetAt(i + 1); ++k) {
    vec4 f = texelFetch(fitEntries, int(k));
    a += outerProduct(positionAt(neighborAt(k)) - qi, f.w * f.xyz);
  }
  vec4 q = fitRotation(i, a, lastRotationOf(i));
  quaternions[pc.writeBase + i] = q;
  if (!kEnergy) return;
  mat3 r = quatToMat(q);
  float e = 0.0;
  uint end = texelFetch(faceOffsets, int(i + 1)).x;
  for (uint k = texelFetch(faceOffsets, int(i)).x; k < end; ++k) {
    uint f = texelFetch(faceIds, int(k)).x;
    uvec3 t = uvec3(corner(f, 0), corner(f, 1), corner(f, 2));
    vec3 p0 = restAt(t.x), p1 = restAt(t.y), p2 = restAt(t.z);
    vec3 q0 = positionAt(t.x), q1 = positionAt(t.y), q2 = positionAt(t.z);
    // Corner c's weight belongs to the opposite edge.
    vec3 d0 = (q1 - q2) - r * (p1 - p2);
    vec3 d1 = (q2 - q0) - r * (p2 - p0);
    vec3 d2 = (q0 - q1) - r * (p0 - p1);
    e += weight(f, 0) * dot(d0, d0) + weight(f, 1) * dot(d1, d1) + weight(f, 2) * dot(d2, d2);
  }
  energy[i] = e;
}

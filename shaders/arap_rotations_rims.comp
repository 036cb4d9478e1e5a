#version 450
// Spokes and rims (Chao et al. 2010): S_i sums c^f_ab (p_a − p_b)(p'_a − p'_b)ᵀ over every
// edge ab of every face f around i; R_i its closest rotation; optionally E_i, the same sum of
// c^f_ab ‖(p'_a − p'_b) − R_i (p_a − p_b)‖².
#include "arap_local.glsl"

layout(std430, binding = kBindPositions) readonly buffer Positions { float positions[]; };
layout(std430, binding = kBindRotations) writeonly buffer Rotations { float rotations[]; };
layout(std430, binding = kBindEnergy) writeonly buffer Energy { float energy[]; };

vec3 currentAt(uint i) { return vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.vertexCount) return;
  uint begin = faceOffsets[i], end = faceOffsets[i + 1];
  mat3 s = mat3(0.0);
  for (uint k = begin; k < end; ++k) {
    uint f = faceIds[k];
    uvec3 t = uvec3(triangles[3 * f], triangles[3 * f + 1], triangles[3 * f + 2]);
    vec3 p0 = restAt(t.x), p1 = restAt(t.y), p2 = restAt(t.z);
    vec3 q0 = currentAt(t.x), q1 = currentAt(t.y), q2 = currentAt(t.z);
    // Corner c's weight belongs to the opposite edge.
    s += cornerWeights[3 * f] * outerProduct(p1 - p2, q1 - q2);
    s += cornerWeights[3 * f + 1] * outerProduct(p2 - p0, q2 - q0);
    s += cornerWeights[3 * f + 2] * outerProduct(p0 - p1, q0 - q1);
  }
  mat3 r = closestRotation(s);
  uint o = 9 * i;  // row-major
  rotations[o] = r[0][0];
  rotations[o + 1] = r[1][0];
  rotations[o + 2] = r[2][0];
  rotations[o + 3] = r[0][1];
  rotations[o + 4] = r[1][1];
  rotations[o + 5] = r[2][1];
  rotations[o + 6] = r[0][2];
  rotations[o + 7] = r[1][2];
  rotations[o + 8] = r[2][2];
  if (pc.computeEnergy == 0) return;
  float e = 0.0;
  for (uint k = begin; k < end; ++k) {
    uint f = faceIds[k];
    uvec3 t = uvec3(triangles[3 * f], triangles[3 * f + 1], triangles[3 * f + 2]);
    vec3 p0 = restAt(t.x), p1 = restAt(t.y), p2 = restAt(t.z);
    vec3 q0 = currentAt(t.x), q1 = currentAt(t.y), q2 = currentAt(t.z);
    vec3 d0 = (q1 - q2) - r * (p1 - p2);
    vec3 d1 = (q2 - q0) - r * (p2 - p0);
    vec3 d2 = (q0 - q1) - r * (p0 - p1);
    e += cornerWeights[3 * f] * dot(d0, d0) + cornerWeights[3 * f + 1] * dot(d1, d1) +
         cornerWeights[3 * f + 2] * dot(d2, d2);
  }
  energy[i] = e;
}

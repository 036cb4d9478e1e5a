#version 450
// Spokes right-hand side: b_i = Σ_j w_ij/2 (R_i + R_j)(p_i − p_j).
#include "arap_local.glsl"

layout(std430, binding = kBindRotations) readonly buffer Rotations { float rotations[]; };
layout(std430, binding = kBindRhs) writeonly buffer Rhs { float rhs[]; };

mat3 rotationAt(uint i) {
  uint o = 9 * i;
  return mat3(rotations[o], rotations[o + 3], rotations[o + 6], rotations[o + 1],
              rotations[o + 4], rotations[o + 7], rotations[o + 2], rotations[o + 5],
              rotations[o + 8]);
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.vertexCount) return;
  vec3 pi = restAt(i);
  mat3 ri = rotationAt(i);
  vec3 b = vec3(0.0);
  for (uint k = offsets[i]; k < offsets[i + 1]; ++k) {
    uint j = neighbors[k];
    b += (0.5 * edgeWeights[k]) * ((ri + rotationAt(j)) * (pi - restAt(j)));
  }
  rhs[3 * i] = b.x;
  rhs[3 * i + 1] = b.y;
  rhs[3 * i + 2] = b.z;
}

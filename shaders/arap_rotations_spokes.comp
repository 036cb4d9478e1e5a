#version 450
// Spokes (Sorkine & Alexa 2007): per vertex i, S_i = Σ_j w_ij (p_i − p_j)(p'_i − p'_j)ᵀ, R_i its
// closest rotation, and optionally E_i = Σ_j w_ij ‖(p'_i − p'_j) − R_i (p_i − p_j)‖².
#include "arap_local.glsl"

layout(std430, binding = kBindPositions) readonly buffer Positions { float positions[]; };
layout(std430, binding = kBindRotations) writeonly buffer Rotations { float rotations[]; };
layout(std430, binding = kBindEnergy) writeonly buffer Energy { float energy[]; };

vec3 currentAt(uint i) { return vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.vertexCount) return;
  vec3 pi = restAt(i), qi = currentAt(i);
  uint begin = offsets[i], end = offsets[i + 1];
  mat3 s = mat3(0.0);
  for (uint k = begin; k < end; ++k) {
    uint j = neighbors[k];
    s += edgeWeights[k] * outerProduct(pi - restAt(j), qi - currentAt(j));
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
    uint j = neighbors[k];
    vec3 d = (qi - currentAt(j)) - r * (pi - restAt(j));
    e += edgeWeights[k] * dot(d, d);
  }
  energy[i] = e;
}

#version 450
// Area-weighted vertex normals of the current positions: n_i = normalize(Σ_{f∋i} (q_b − q_a) ×
// (q_c − q_a)); (0, 0, 1) where the faces around i have no area.
#include "arap_local.glsl"

layout(std430, binding = kBindPositions) readonly buffer Positions { float positions[]; };
layout(std430, binding = kBindNormals) writeonly buffer Normals { float normals[]; };

vec3 currentAt(uint i) { return vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.vertexCount) return;
  vec3 n = vec3(0.0);
  for (uint k = faceOffsets[i]; k < faceOffsets[i + 1]; ++k) {
    uint f = faceIds[k];
    vec3 a = currentAt(triangles[3 * f]);
    n += cross(currentAt(triangles[3 * f + 1]) - a, currentAt(triangles[3 * f + 2]) - a);
  }
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);
  normals[3 * i] = n.x;
  normals[3 * i + 1] = n.y;
  normals[3 * i + 2] = n.z;
}

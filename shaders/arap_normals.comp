#version 450
// Area-weighted vertex normals of the drawn positions: n_i = normalize(Σ_{f∋i} (q_b − q_a) ×
// (q_c − q_a)); (0, 0, 1) where the faces around i have no area.
#include "arap_local.glsl"

layout(binding = kBindFaceOffsets) uniform usamplerBuffer faceOffsets;
layout(binding = kBindFaceIds) uniform usamplerBuffer faceIds;
layout(binding = kBindTriangles) uniform usamplerBuffer triangles;
layout(std430, binding = kBindDrawPositions) readonly buffer Drawn { float drawn[]; };
layout(std430, binding = kBindNormals) writeonly buffer Normals { float normals[]; };

vec3 drawnAt(uint i) { return vec3(drawn[3 * i], drawn[3 * i + 1], drawn[3 * i + 2]); }
uint corner(uint f, uint c) { return texelFetch(triangles, int(3 * f + c)).x; }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.vertexCount) return;
  vec3 n = vec3(0.0);
  uint end = texelFetch(faceOffsets, int(i + 1)).x;
  for (uint k = texelFetch(faceOffsets, int(i)).x; k < end; ++k) {
    uint f = texelFetch(faceIds, int(k)).x;
    vec3 a = drawnAt(corner(f, 0));
    n += cross(drawnAt(corner(f, 1)) - a, drawnAt(corner(f, 2)) - a);
  }
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);
  normals[3 * i] = n.x;
  normals[3 * i + 1] = n.y;
  normals[3 * i + 2] = n.z;
}

#version 450
// Spokes-and-rims right-hand side:
//   b_i = Σ_{f∋i} Σ_{j∈f, j≠i} c^f_ij/3 (R_a + R_b + R_c)(p_i − p_j), a, b, c the corners of f.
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
  vec3 b = vec3(0.0);
  for (uint k = faceOffsets[i]; k < faceOffsets[i + 1]; ++k) {
    uint f = faceIds[k];
    uvec3 t = uvec3(triangles[3 * f], triangles[3 * f + 1], triangles[3 * f + 2]);
    mat3 sum = rotationAt(t.x) + rotationAt(t.y) + rotationAt(t.z);
    // Rotate the face so that i is corner 0: edges (i, t1) and (i, t2) carry the weights of
    // corners 2 and 1.
    uint c = t.x == i ? 0u : (t.y == i ? 1u : 2u);
    uint j1 = triangles[3 * f + (c + 1) % 3], j2 = triangles[3 * f + (c + 2) % 3];
    float w1 = cornerWeights[3 * f + (c + 2) % 3], w2 = cornerWeights[3 * f + (c + 1) % 3];
    b += sum * ((w1 / 3.0) * (pi - restAt(j1)) + (w2 / 3.0) * (pi - restAt(j2)));
  }
  rhs[3 * i] = b.x;
  rhs[3 * i + 1] = b.y;
  rhs[3 * i + 2] = b.z;
}

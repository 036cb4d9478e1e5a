#version 450
// Area-weighted vertex normals: each vertex sums the (unnormalised) normals of its incident
// faces, found through a CSR vertex → face list, so no atomics are needed and the result does
// not depend on scheduling.
#include "render_shared.h"

layout(local_size_x = kNormalsGroupSize) in;

layout(std430, binding = kNormalsPositions) readonly buffer Positions { float positions[]; };
layout(std430, binding = kNormalsTriangles) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = kNormalsFaceOffsets) readonly buffer FaceOffsets { uint faceOffsets[]; };
layout(std430, binding = kNormalsFaces) readonly buffer Faces { uint faces[]; };
layout(std430, binding = kNormalsOut) writeonly buffer Normals { float normals[]; };

layout(push_constant) uniform Push { NormalsPush pc; };

vec3 position(uint v) {
  return vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
}

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.counts.x) return;
  vec3 n = vec3(0.0);
  for (uint k = faceOffsets[v]; k < faceOffsets[v + 1]; ++k) {
    uint f = faces[k];
    vec3 a = position(triangles[3 * f]);
    vec3 b = position(triangles[3 * f + 1]);
    vec3 c = position(triangles[3 * f + 2]);
    n += cross(b - a, c - a);
  }
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);
  normals[3 * v] = n.x;
  normals[3 * v + 1] = n.y;
  normals[3 * v + 2] = n.z;
}

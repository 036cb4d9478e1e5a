#version 450
// Vertex normals (normals.glsl) reading uniform texel buffers, for meshes whose arrays fit the
// device's texel views. On lavapipe a storage-buffer load with a different address in each
// invocation becomes a loop with a branch per invocation; a texel fetch does not (igea, 134k
// vertices: 11 instead of 17 ms there).
#include "render_shared.h"

layout(binding = kNormalsPositions) uniform samplerBuffer positions;     // R32_SFLOAT
layout(binding = kNormalsTriangles) uniform usamplerBuffer triangles;    // R32_UINT
layout(binding = kNormalsFaceOffsets) uniform usamplerBuffer faceOffsets;
layout(binding = kNormalsFaces) uniform usamplerBuffer faces;

vec3 position(uint v) {
  int i = int(3 * v);
  return vec3(texelFetch(positions, i).x, texelFetch(positions, i + 1).x,
              texelFetch(positions, i + 2).x);
}
uint corner(uint f, uint k) { return texelFetch(triangles, int(3 * f + k)).x; }
uint faceOffset(uint v) { return texelFetch(faceOffsets, int(v)).x; }
uint incidentFace(uint k) { return texelFetch(faces, int(k)).x; }

#include "normals.glsl"

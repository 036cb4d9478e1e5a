#version 450
// Vertex normals (normals.glsl) reading storage buffers: for any mesh.
#include "render_shared.h"

layout(std430, binding = kNormalsPositions) readonly buffer Positions { float positions[]; };
layout(std430, binding = kNormalsTriangles) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = kNormalsFaceOffsets) readonly buffer FaceOffsets { uint faceOffsets[]; };
layout(std430, binding = kNormalsFaces) readonly buffer Faces { uint faces[]; };

vec3 position(uint v) {
  return vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
}
uint corner(uint f, uint k) { return triangles[3 * f + k]; }
uint faceOffset(uint v) { return faceOffsets[v]; }
uint incidentFace(uint k) { return faces[k]; }

#include "normals.glsl"

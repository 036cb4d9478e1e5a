// Area-weighted vertex normals: each vertex sums the (unnormalised) normals of its incident
// faces, found through a CSR vertex → face list, so no atomics are needed and the result does
// not depend on scheduling. The including shader declares how its inputs are read:
//   vec3 position(uint v); uint corner(uint f, uint k); uint faceOffset(uint v);
//   uint incidentFace(uint k).
#ifndef ARAP_NORMALS_GLSL
#define ARAP_NORMALS_GLSL

layout(local_size_x = kNormalsGroupSize) in;

layout(std430, binding = kNormalsOut) writeonly buffer Normals { float normals[]; };

layout(push_constant) uniform Push { NormalsPush pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.counts.x) return;
  vec3 n = vec3(0.0);
  for (uint k = faceOffset(v); k < faceOffset(v + 1); ++k) {
    uint f = incidentFace(k);
    vec3 a = position(corner(f, 0));
    vec3 b = position(corner(f, 1));
    vec3 c = position(corner(f, 2));
    n += cross(b - a, c - a);
  }
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);
  normals[3 * v] = n.x;
  normals[3 * v + 1] = n.y;
  normals[3 * v + 2] = n.z;
}

#endif

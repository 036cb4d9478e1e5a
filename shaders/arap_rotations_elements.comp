#version 450
// The elements energy (libigl's ARAP_ENERGY_TYPE_ELEMENTS): one rotation per element t (a
// tetrahedron, or a triangle), the closest to A_t = Σ_ab c^t_ab (p'_a − p'_b)(p_a − p_b)ᵀ over
// the element's edges, warm-started from the element's last rotation; with kEnergy,
// E_t = Σ_ab c^t_ab ‖(p'_a − p'_b) − R_t (p_a − p_b)‖². The rest edges p_a − p_b and their
// weights c^t_ab are fit entries made on the host in double (gpu_local_step.cpp).
#include "arap_local.glsl"

// 4: tetrahedra, six edges (0,1), (0,2), (0,3), (1,2), (1,3), (2,3); 3: triangles, edge k
// (k+1, k+2) mod 3 (ArapModel's kTetEdges and kTriangleEdges).
layout(constant_id = 4) const uint kCorners = 4u;

layout(binding = kBindFitEntries) uniform samplerBuffer fitEntries;
layout(binding = kBindElementCorners) uniform usamplerBuffer elementCorners;
layout(std430, binding = kBindQuaternions) writeonly buffer Quaternions { vec4 quaternions[]; };
layout(std430, binding = kBindEnergy) writeonly buffer Energy { float energy[]; };

const uint kTetA[6] = uint[](0u, 0u, 0u, 1u, 1u, 2u);
const uint kTetB[6] = uint[](1u, 2u, 3u, 2u, 3u, 3u);
const uint kTriangleA[3] = uint[](1u, 2u, 0u);
const uint kTriangleB[3] = uint[](2u, 0u, 1u);

uint edgeCount() { return kCorners == 4u ? 6u : 3u; }
uint edgeStart(uint k) { return kCorners == 4u ? kTetA[k] : kTriangleA[k]; }
uint edgeEnd(uint k) { return kCorners == 4u ? kTetB[k] : kTriangleB[k]; }

void main() {
  uint t;
  if (!fittedRotation(t)) return;
  vec3 q[4];
  for (uint c = 0u; c < kCorners; ++c)
    q[c] = positionAt(texelFetch(elementCorners, int(kCorners * t + c)).x);
  uint first = edgeCount() * t;
  mat3 a = mat3(0.0);
  for (uint k = 0u; k < edgeCount(); ++k) {
    vec4 f = texelFetch(fitEntries, int(first + k));
    a += outerProduct(q[edgeStart(k)] - q[edgeEnd(k)], f.w * f.xyz);
  }
  vec4 r = fitRotation(t, a, lastRotationOf(t));
  quaternions[pc.writeBase + t] = r;
  if (!kEnergy) return;
  mat3 m = quatToMat(r);
  float e = 0.0;
  for (uint k = 0u; k < edgeCount(); ++k) {
    vec4 f = texelFetch(fitEntries, int(first + k));
    vec3 d = (q[edgeStart(k)] - q[edgeEnd(k)]) - m * f.xyz;
    e += f.w * dot(d, d);
  }
  energy[t] = e;
}

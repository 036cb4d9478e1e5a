#version 450
// The right-hand side of the global step for every energy, b_i = R_i c_i + Σ_j R_j g_ij, with
// c_i and g_ij made on the host from the rest pose and the weights (gpu_local_step.cpp):
//   spokes, sr_arap: b_i = Σ_j w_ij/2 (R_i + R_j)(p_i − p_j)
//   spokes_and_rims: b_i = Σ_{f∋i} Σ_{j∈f, j≠i} c^f_ij/3 (R_a + R_b + R_c)(p_i − p_j)
//   elements:        b_i = Σ_{t∋i} R_t v_it, v_it = Σ_{j∈t, j≠i} c^t_ij (p_i − p_j)
// so a vertex reads one entry and one quaternion per neighbour (per element around it, whose
// ids the entries carry, with no self term). With kEnergy and kSmoothing it also adds sr_arap's
// s_i Σ_j ‖R_i − R_j‖²_F to E_i.
#include "arap_local.glsl"

// The elements energy: the offsets and entries list the elements around each vertex.
layout(constant_id = 4) const bool kElements = false;

layout(binding = kBindRhsEntries) uniform samplerBuffer rhsEntries;
layout(binding = kBindSelfTerms) uniform samplerBuffer selfTerms;
layout(std430, binding = kBindRhs) writeonly buffer Rhs { float rhs[]; };
layout(std430, binding = kBindEnergy) buffer Energy { float energy[]; };

// This fit's rotation of vertex (or element) i (the pass after the fit reads the half it wrote).
vec4 rotationOf(uint i) { return texelFetch(lastQuaternions, int(pc.writeBase + i)); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.vertexCount) return;
  vec3 b = vec3(0.0);
  vec4 qi = vec4(0.0, 0.0, 0.0, 1.0);
  vec4 self = vec4(0.0);
  if (!kElements) {
    qi = rotationOf(i);
    self = texelFetch(selfTerms, int(i));
    b = quatRotate(qi, self.xyz);
  }
  float smoothing = 0.0;
  for (uint k = offsetAt(i); k < offsetAt(i + 1); ++k) {
    vec4 g = texelFetch(rhsEntries, int(k));
    vec4 qj = rotationOf(floatBitsToUint(g.w));
    b += quatRotate(qj, g.xyz);
    if (kEnergy && kSmoothing) smoothing += rotationDistance2(qi, qj);
  }
  rhs[3 * i] = b.x;
  rhs[3 * i + 1] = b.y;
  rhs[3 * i + 2] = b.z;
  if (kEnergy && kSmoothing) energy[i] += self.w * smoothing;
}

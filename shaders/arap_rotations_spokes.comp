#version 450
// Spokes (Sorkine & Alexa 2007) and sr_arap (Levi & Gotsman 2014): per vertex i, the covariance
// A_i = Σ_j w_ij (p'_j − p'_i)(p_j − p_i)ᵀ, plus s_i Σ_j R_j (the last fit's rotations) for
// sr_arap; R_i its closest rotation, warm-started from the last one; and with kEnergy
// E_i = Σ_j w_ij ‖(p'_j − p'_i) − R_i (p_j − p_i)‖² (sr_arap's smoothing term is added by the
// right-hand-side pass, which sees the neighbours' new rotations).
#include "arap_local.glsl"

layout(binding = kBindFitEntries) uniform samplerBuffer fitEntries;
layout(binding = kBindSelfTerms) uniform samplerBuffer selfTerms;
layout(std430, binding = kBindQuaternions) writeonly buffer Quaternions { vec4 quaternions[]; };
layout(std430, binding = kBindEnergy) writeonly buffer Energy { float energy[]; };

void main() {
  uint i;
  if (!fittedRotation(i)) return;
  vec3 qi = positionAt(i);
  uint begin = offsetAt(i), end = offsetAt(i + 1);
  mat3 a = mat3(0.0);
  for (uint k = begin; k < end; ++k) {
    vec4 f = texelFetch(fitEntries, int(k));
    a += outerProduct(positionAt(neighborAt(k)) - qi, f.w * f.xyz);
  }
  if (kSmoothing) {
    // Σ_j R_j from the ten distinct products of the quaternions (R is quadratic in q).
    vec4 d = vec4(0.0);  // xx, yy, zz, ww
    vec3 o = vec3(0.0);  // xy, xz, yz
    vec3 s = vec3(0.0);  // xw, yw, zw
    for (uint k = begin; k < end; ++k) {
      vec4 r = lastRotationOf(neighborAt(k));
      d += r * r;
      o += r.xxy * r.yzz;
      s += r.xyz * r.w;
    }
    float c = texelFetch(selfTerms, int(i)).w;
    a += c * mat3(d.w + d.x - d.y - d.z, 2.0 * (o.x + s.z), 2.0 * (o.y - s.y),
                  2.0 * (o.x - s.z), d.w - d.x + d.y - d.z, 2.0 * (o.z + s.x),
                  2.0 * (o.y + s.y), 2.0 * (o.z - s.x), d.w - d.x - d.y + d.z);
  }
  vec4 q = fitRotation(i, a, lastRotationOf(i));
  quaternions[pc.writeBase + i] = q;
  if (!kEnergy) return;
  mat3 r = quatToMat(q);
  float e = 0.0;
  for (uint k = begin; k < end; ++k) {
    vec4 f = texelFetch(fitEntries, int(k));
    vec3 d = (positionAt(neighborAt(k)) - qi) - r * f.xyz;
    e += f.w * dot(d, d);
  }
  energy[i] = e;
}

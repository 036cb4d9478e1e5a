// Buffers and helpers of the local-step shaders (see arap_shared.h for the layouts).
#ifndef ARAP_LOCAL_GLSL
#define ARAP_LOCAL_GLSL

#include "arap_shared.h"

layout(local_size_x = kLocalGroupSize) in;

layout(push_constant) uniform PushBlock { LocalStepPush pc; };

// Specialization constants: the pipelines of a fit with and without energy, with and without
// the sr_arap term, are compiled apart, so no invocation pays for a branch that is off.
layout(constant_id = 0) const bool kEnergy = false;
layout(constant_id = 1) const bool kSmoothing = false;
// The rotation passes run twice: over every vertex with Newton steps, listing those that do not
// settle, then (kFallback, an indirect dispatch) over that list with the robust fit. llvmpipe
// runs both sides of a branch for a SIMD row, masked, so an inline fallback would cost every
// vertex a Jacobi sweep; listed, it costs only the vertices that need it.
layout(constant_id = 2) const bool kFallback = false;
// Planar meshes (ArapModel::dimension 2): rotations about z, fitted in closed form to the xy
// block of the covariance, so there is neither a Newton pass nor a fallback list.
layout(constant_id = 3) const bool kPlanar = false;

layout(binding = kBindOffsets) uniform usamplerBuffer offsets;
layout(binding = kBindNeighbors) uniform usamplerBuffer neighbors;
layout(binding = kBindPositions) uniform samplerBuffer positions;
layout(binding = kBindLastQuaternions) uniform samplerBuffer lastQuaternions;

uint offsetAt(uint i) { return texelFetch(offsets, int(i)).x; }
uint neighborAt(uint k) { return texelFetch(neighbors, int(k)).x; }
vec3 positionAt(uint i) { return texelFetch(positions, int(i)).xyz; }
// The last fit's rotation of vertex i.
vec4 lastRotationOf(uint i) { return texelFetch(lastQuaternions, int(pc.readBase + i)); }

// Unit quaternions as vec4(x, y, z, w), w the scalar part (Hamilton's convention: R(p ⊗ q) =
// R(p) R(q)).
vec4 quatMul(vec4 p, vec4 q) {
  return vec4(p.w * q.xyz + q.w * p.xyz + cross(p.xyz, q.xyz), p.w * q.w - dot(p.xyz, q.xyz));
}

mat3 quatToMat(vec4 q) {
  float x = q.x, y = q.y, z = q.z, w = q.w;
  // Columns of R.
  return mat3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y),
              2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x),
              2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y));
}

// R(q) v without forming R: v + 2w (u × v) + 2u × (u × v), u = q.xyz.
vec3 quatRotate(vec4 q, vec3 v) {
  vec3 t = 2.0 * cross(q.xyz, v);
  return v + q.w * t + cross(q.xyz, t);
}

// ‖R(p) − R(q)‖²_F = 8 (1 − (p·q)²) for unit p, q, written by Lagrange's identity as
// 8 Σ_{a<b} (p_a q_b − p_b q_a)², which keeps its relative precision when p ≈ ±q.
float rotationDistance2(vec4 p, vec4 q) {
  vec3 u = p.xyz * q.w - q.xyz * p.w;
  vec3 v = cross(p.xyz, q.xyz);
  return 8.0 * (dot(u, u) + dot(v, v));
}

// One cyclic-Jacobi rotation zeroing a[p][q] of the symmetric 4×4 `a`; `v` accumulates the
// eigenvectors as columns. (Golub & Van Loan, Matrix Computations, §8.5.2.)
void jacobiRotate(inout mat4 a, inout mat4 v, int p, int q) {
  float apq = a[q][p];
  if (apq == 0.0) return;
  float theta = (a[q][q] - a[p][p]) / (2.0 * apq);
  float t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
  if (theta == 0.0) t = 1.0;
  float c = inversesqrt(t * t + 1.0);
  float s = t * c;
  // a ← Jᵀ a J as two column updates: b = a J, then (bᵀ J)ᵀ = Jᵀ b, which is symmetric, so
  // the final transpose can be left out. Whole columns only: no dynamic indexing of a mat4,
  // which some drivers (llvmpipe) would spill to memory.
  vec4 colP = a[p], colQ = a[q];
  a[p] = c * colP - s * colQ;
  a[q] = s * colP + c * colQ;
  a = transpose(a);
  colP = a[p];
  colQ = a[q];
  a[p] = c * colP - s * colQ;
  a[q] = s * colP + c * colQ;
  vec4 vP = v[p], vQ = v[q];
  v[p] = c * vP - s * vQ;
  v[q] = s * vP + c * vQ;
}

// The robust fit, for what the Newton steps below do not settle: the unit quaternion
// maximising tr(R S) for S = Σ w e e'ᵀ (rest × deformed; s[c][r] = S(r, c)). Horn 1987
// ("Closed-form solution of absolute orientation using unit quaternions"): the eigenvector of
// the largest eigenvalue of a symmetric 4×4 built from S. This equals V Uᵀ of S = U Σ Vᵀ with
// the reflection case fixed, and needs no SᵀS, so it stays accurate in float for rank-2 (flat)
// and rank-1 covariances. With `enabled` false it costs less: the sweeps start on a
// diagonal matrix and stop after one sweep.
vec4 hornQuaternion(mat3 s, bool enabled) {
  float sxx = s[0][0], sxy = s[1][0], sxz = s[2][0];
  float syx = s[0][1], syy = s[1][1], syz = s[2][1];
  float szx = s[0][2], szy = s[1][2], szz = s[2][2];
  // Symmetric, so the column-major constructor order does not matter.
  mat4 a = mat4(sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,
                syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,
                szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,
                sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz);
  if (!enabled) a = mat4(0.0);
  mat4 v = mat4(1.0);
  for (int sweep = 0; sweep < 10; ++sweep) {
    float off = a[1][0] * a[1][0] + a[2][0] * a[2][0] + a[3][0] * a[3][0] +
                a[2][1] * a[2][1] + a[3][1] * a[3][1] + a[3][2] * a[3][2];
    float diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2] + a[3][3] * a[3][3];
    if (off <= 1e-14 * diag) break;
    jacobiRotate(a, v, 0, 1);
    jacobiRotate(a, v, 0, 2);
    jacobiRotate(a, v, 0, 3);
    jacobiRotate(a, v, 1, 2);
    jacobiRotate(a, v, 1, 3);
    jacobiRotate(a, v, 2, 3);
  }
  // Ties (S = 0) keep the first column: the identity quaternion.
  vec4 q = v[0];
  float best = a[0][0];
  if (a[1][1] > best) { best = a[1][1]; q = v[1]; }
  if (a[2][2] > best) { best = a[2][2]; q = v[2]; }
  if (a[3][3] > best) { best = a[3][3]; q = v[3]; }
  q = normalize(q);
  return vec4(q.y, q.z, q.w, q.x);  // Horn's order is (w, x, y, z)
}

layout(std430, binding = kBindFallbacks) buffer Fallbacks {
  uint fallbackGroups;  // then 1, 1: a VkDispatchIndirectCommand
  uint fallbackY;
  uint fallbackZ;
  uint fallbackCount;
  uint fallbackList[];
};

// The vertex (or element) whose rotation this invocation fits, or false when it has none.
bool fittedRotation(out uint i) {
  uint id = gl_GlobalInvocationID.x;
  if (kFallback) {
    if (id >= fallbackCount) return false;
    i = fallbackList[id];
    return true;
  }
  i = id;
  return id < pc.rotationCount;
}

// The rotation about z maximising tr(R A ᵀ) over the xy block of A (deformed × rest): with
// c = A00 + A11 and s = A10 − A01, R turns by θ = atan2(s, c). Its quaternion (0, 0, sin θ/2,
// cos θ/2) is proportional to (s, r + c) and to (r − c, s), r = |(c, s)| (s² = (r − c)(r + c));
// the first is taken for c ≥ 0 and the second for c < 0, so neither loses its precision by
// cancellation. A zero block gives the identity, as atan2(0, 0) = 0 does.
vec4 planarQuaternion(mat3 a) {
  float c = a[0][0] + a[1][1], s = a[0][1] - a[1][0];
  float r = length(vec2(c, s));
  if (r == 0.0) return vec4(0.0, 0.0, 0.0, 1.0);
  vec2 h = c >= 0.0 ? vec2(s, r + c) : vec2(r - c, s);
  h = normalize(h);
  return vec4(0.0, 0.0, h.x, h.y);
}

// Newton steps of the fit before the robust one takes over.
const int kNewtonSteps = 5;

// The rotation R maximising tr(R A ᵀ) = Σ_k r_k · a_k, A = Σ w e' eᵀ (deformed × rest, the
// transpose of the CPU's S; r_k, a_k the columns), warm-started from `q`, the same vertex's last
// rotation. Each step turns R by ω, R ← exp([ω]×) R, with B = A Rᵀ:
//   gradient g = axial(B − Bᵀ), Hessian H = tr(B) I − sym(B), ω = H⁻¹ g
// (Newton's method on SO(3); Müller et al. 2016, "A Robust Method to Extract the Rotational Part
// of Deformations", take ω = g / |tr B|, which is H replaced by its trace part and converges
// only linearly when the one-ring is anisotropic). Where H is not positive definite, the
// Müller step is taken instead.
//
// Why the result is the global maximum: at a critical point B is symmetric, and H is positive
// definite only at the maximum over SO(3) (at the others tr(B) − λ_k ≤ 0 for some eigenvalue
// λ_k of B). So a converged step with a positive definite H is accepted (`converged`); anything
// else (near rank ≤ 1 covariances, a warm start on the far side of a saddle, five steps not
// enough) is left to hornQuaternion, as every fit was before.
vec4 newtonRotation(mat3 a, vec4 q, out bool converged) {
  converged = false;
  for (int step = 0; step < kNewtonSteps; ++step) {
    mat3 b = a * transpose(quatToMat(q));
    vec3 g = vec3(b[1][2] - b[2][1], b[2][0] - b[0][2], b[0][1] - b[1][0]);
    float t = b[0][0] + b[1][1] + b[2][2];
    float h00 = t - b[0][0], h11 = t - b[1][1], h22 = t - b[2][2];
    float h01 = -0.5 * (b[1][0] + b[0][1]), h02 = -0.5 * (b[2][0] + b[0][2]);
    float h12 = -0.5 * (b[2][1] + b[1][2]);
    // Cofactors of the symmetric H: H⁻¹ = C / det.
    float c00 = h11 * h22 - h12 * h12, c01 = h02 * h12 - h01 * h22;
    float c02 = h01 * h12 - h02 * h11, c11 = h00 * h22 - h02 * h02;
    float c12 = h01 * h02 - h00 * h12, c22 = h00 * h11 - h01 * h01;
    float det = h00 * c00 + h01 * c01 + h02 * c02;
    // Sylvester's criterion with a margin well above float rounding of H (≈ 1e-7 t).
    float t2 = t * t;
    bool definite = t > 0.0 && h00 > 1e-5 * t && c22 > 1e-5 * t2 && det > 1e-5 * t2 * t;
    vec3 w = definite ? vec3(c00 * g.x + c01 * g.y + c02 * g.z, c01 * g.x + c11 * g.y + c12 * g.z,
                             c02 * g.x + c12 * g.y + c22 * g.z) / det
                      : g / (abs(t) + 1e-30);
    float w2 = dot(w, w);
    if (w2 > 1.0) w *= inversesqrt(w2);  // at most a radian per step
    q = normalize(quatMul(vec4(0.5 * w, 1.0), q));
    // What is left after a Newton step of size |ω| is about κ |ω|², κ ≤ t³ / det the
    // conditioning of the fit: accept below 1e-6 rad.
    if (definite && w2 * t2 * t < 1e-6 * det) {
      converged = true;
      break;
    }
  }
  return q;
}

// R_i for the covariance A (see newtonRotation), `last` its last value: Newton steps in the
// first pass, which lists vertex (element) i when they do not settle; the robust fit in the
// second; the closed form in the plane.
vec4 fitRotation(uint i, mat3 a, vec4 last) {
  if (kPlanar) return planarQuaternion(a);
  if (kFallback) return hornQuaternion(transpose(a), true);
  bool converged;
  vec4 q = newtonRotation(a, last, converged);
  if (!converged) {
    uint slot = atomicAdd(fallbackCount, 1u);
    fallbackList[slot] = i;
    if (slot % kLocalGroupSize == 0) atomicAdd(fallbackGroups, 1u);
  }
  return q;
}

#endif

// Buffers and helpers of the local-step shaders (see arap_shared.h for the layouts).
#ifndef ARAP_LOCAL_GLSL
#define ARAP_LOCAL_GLSL

#include "arap_shared.h"

layout(local_size_x = kLocalGroupSize) in;

layout(push_constant) uniform PushBlock { LocalStepPush pc; };

layout(std430, binding = kBindOffsets) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = kBindNeighbors) readonly buffer Neighbors { uint neighbors[]; };
layout(std430, binding = kBindEdgeWeights) readonly buffer EdgeWeights { float edgeWeights[]; };
layout(std430, binding = kBindRest) readonly buffer Rest { float rest[]; };
layout(std430, binding = kBindFaceOffsets) readonly buffer FaceOffsets { uint faceOffsets[]; };
layout(std430, binding = kBindFaceIds) readonly buffer FaceIds { uint faceIds[]; };
layout(std430, binding = kBindTriangles) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = kBindCornerWeights) readonly buffer Corners { float cornerWeights[]; };

vec3 restAt(uint i) { return vec3(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]); }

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

// The rotation R maximising tr(R S), i.e. minimising Σ w ‖e' − R e‖² for S = Σ w e e'ᵀ
// (s[c][r] = S(r, c)). Horn 1987 ("Closed-form solution of absolute orientation using unit
// quaternions"): R is the unit quaternion of the largest eigenvalue of a symmetric 4×4 built
// from S. This equals V Uᵀ of S = U Σ Vᵀ with the reflection case fixed, and needs no SᵀS, so
// it stays accurate in float for rank-2 (flat) and rank-1 covariances: the eigen-gap is
// 2(σ2 + σ3), or 2(σ2 − σ3) when det S < 0, exactly the problem's own conditioning.
mat3 closestRotation(mat3 s) {
  float sxx = s[0][0], sxy = s[1][0], sxz = s[2][0];
  float syx = s[0][1], syy = s[1][1], syz = s[2][1];
  float szx = s[0][2], szy = s[1][2], szz = s[2][2];
  // Symmetric, so the column-major constructor order does not matter.
  mat4 a = mat4(sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,
                syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,
                szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,
                sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz);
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
  float w = q.x, x = q.y, y = q.z, z = q.w;
  // Columns of R.
  return mat3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y),
              2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x),
              2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y));
}

#endif

#version 450
// Screen-space ambient occlusion (normal-oriented hemisphere, after Crytek's SSAO as refined by
// Bavoil & Sainz, "Screen Space Ambient Occlusion", 2008), at the AO target's resolution.
// Positions come from sample 0 of the multisampled depth buffer (so silhouettes do not mix
// depths), normals from its neighbours. The per-pixel rotation is interleaved gradient noise (Jimenez
// 2014); blur.frag removes the resulting noise.
#include "render_shared.h"

layout(set = 0, binding = kPostDepth) uniform sampler2DMS depthTex;
layout(push_constant) uniform Push { PostPush pc; };

layout(location = 0) out vec2 outAo;  // occlusion factor (1: open), view distance (0: none)

const int kSamples = 12;
const float kGoldenAngle = 2.39996323;
const float kContrast = 1.8;

float viewDistance(ivec2 pixel) {
  float d = texelFetch(depthTex, pixel, 0).r;
  return d >= 1.0 ? 0.0 : pc.proj.w / (d + pc.proj.z);
}

vec3 viewPosition(vec2 pixel, float distance) {
  vec2 ndc = pixel / pc.extent.xy * 2.0 - 1.0;
  return vec3(ndc.x * distance / pc.proj.x, ndc.y * distance / pc.proj.y, -distance);
}

// The neighbour on the same surface: of the two on an axis, the one nearer in depth.
vec3 neighbourDelta(ivec2 pixel, ivec2 axis, vec3 p, ivec2 size) {
  ivec2 a = clamp(pixel + axis, ivec2(0), size - 1);
  ivec2 b = clamp(pixel - axis, ivec2(0), size - 1);
  float da = viewDistance(a);
  float db = viewDistance(b);
  vec3 pa = viewPosition(vec2(a) + 0.5, da) - p;
  vec3 pb = p - viewPosition(vec2(b) + 0.5, db);
  bool useA = da > 0.0 && (db <= 0.0 || abs(pa.z) <= abs(pb.z));
  return useA ? pa : pb;
}

float gradientNoise(vec2 p) { return fract(52.9829189 * fract(dot(p, vec2(0.06711056, 0.00583715)))); }

void main() {
  ivec2 size = ivec2(pc.extent.xy);
  vec2 scale = pc.extent.xy / pc.extent.zw;
  ivec2 pixel = min(ivec2(gl_FragCoord.xy * scale), size - 1);
  float distance = viewDistance(pixel);
  if (distance <= 0.0) {
    outAo = vec2(1.0, 0.0);
    return;
  }
  vec3 p = viewPosition(vec2(pixel) + 0.5, distance);
  vec3 n = cross(neighbourDelta(pixel, ivec2(1, 0), p, size),
                 neighbourDelta(pixel, ivec2(0, 1), p, size));
  n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 0.0, 1.0);
  if (dot(n, p) > 0.0) n = -n;  // towards the camera

  float angle = 6.28318531 * gradientNoise(gl_FragCoord.xy);
  vec3 r = vec3(cos(angle), sin(angle), 0.0);
  vec3 t = r - n * dot(r, n);
  if (dot(t, t) < 1e-4) t = vec3(-r.y, r.x, 0.0) - n * dot(vec3(-r.y, r.x, 0.0), n);
  t = normalize(t);
  vec3 b = cross(n, t);

  float radius = pc.ao.x;
  float bias = pc.ao.y;
  float occlusion = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    // Cosine-weighted directions on a golden-angle spiral; lengths grow quadratically so that
    // more samples fall near the point.
    float u = (float(i) + 0.5) / float(kSamples);
    float sinTheta = sqrt(u);
    float phi = float(i) * kGoldenAngle;
    vec3 d = vec3(sinTheta * cos(phi), sinTheta * sin(phi), sqrt(1.0 - u));
    float len = fract(float(i) * 0.618034 + 0.37);
    len = mix(0.12, 1.0, len * len);
    vec3 s = p + (t * d.x + b * d.y + n * d.z) * (radius * len);

    vec2 ndc = vec2(pc.proj.x * s.x, pc.proj.y * s.y) / -s.z;
    ivec2 q = ivec2((ndc * 0.5 + 0.5) * pc.extent.xy);
    if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
    float sceneDistance = viewDistance(q);
    if (sceneDistance <= 0.0) continue;
    float range = smoothstep(0.0, 1.0, radius / abs(distance - sceneDistance));
    occlusion += sceneDistance < -s.z - bias ? range : 0.0;
  }
  // Scaled up: a point is rarely more than half occluded, and the blur softens it further.
  outAo = vec2(max(0.0, 1.0 - kContrast * occlusion / float(kSamples)), distance);
}

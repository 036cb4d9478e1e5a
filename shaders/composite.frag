#version 450
// Final pass: gradient background, resolved scene colour (premultiplied by its coverage) times
// the blurred AO, brought up to full resolution by a depth-aware bilinear upsample.
#include "render_shared.h"

layout(set = 0, binding = kPostInput0) uniform sampler2D sceneColor;  // sRGB view: linear
layout(set = 0, binding = kPostInput1) uniform sampler2D aoTex;
layout(set = 0, binding = kPostDepth) uniform sampler2D depthTex;
layout(push_constant) uniform Push { PostPush pc; };

layout(location = 0) out vec4 outColor;

float upsampledAo(ivec2 pixel) {
  float d = texelFetch(depthTex, pixel, 0).r;
  float depth = d >= 1.0 ? 0.0 : pc.proj.w / (d + pc.proj.z);
  vec2 scale = pc.extent.zw / pc.extent.xy;
  vec2 coord = (vec2(pixel) + 0.5) * scale - 0.5;
  ivec2 base = ivec2(floor(coord));
  vec2 f = coord - vec2(base);
  ivec2 size = ivec2(pc.extent.zw);
  float sum = 0.0;
  float weights = 0.0;
  for (int j = 0; j <= 1; ++j) {
    for (int i = 0; i <= 1; ++i) {
      vec2 s = texelFetch(aoTex, clamp(base + ivec2(i, j), ivec2(0), size - 1), 0).xy;
      if (s.y <= 0.0) continue;
      float w = (i == 0 ? 1.0 - f.x : f.x) * (j == 0 ? 1.0 - f.y : f.y) + 1e-3;
      if (depth > 0.0) w /= 1e-3 * depth + abs(s.y - depth);
      sum += w * s.x;
      weights += w;
    }
  }
  return weights > 0.0 ? sum / weights : 1.0;
}

vec3 encodeSrgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 scene = texelFetch(sceneColor, pixel, 0);
  float t = gl_FragCoord.y / pc.extent.y;
  vec3 background = mix(pc.backgroundTop.rgb, pc.backgroundBottom.rgb, t);
  // A soft vignette keeps the eye in the middle.
  vec2 c = gl_FragCoord.xy / pc.extent.xy - 0.5;
  background *= 1.0 - 0.25 * dot(c, c);
  float ao = 1.0;
  if (pc.ao.w > 0.0 && scene.a > 0.0) ao = mix(1.0, upsampledAo(pixel), pc.ao.z);
  vec3 color = background * (1.0 - scene.a) + scene.rgb * ao;
  if (pc.mode.z != 0u) color = vec3(ao);
  outColor = vec4(pc.mode.y != 0u ? encodeSrgb(color) : color, 1.0);
}

#version 450
// One axis of a depth-aware (bilateral) Gaussian blur of the AO target; run twice, horizontal
// then vertical. Taps on another surface (depth far from the centre's) get no weight. The
// weights avoid exp(), which is slow on a CPU rasteriser.
#include "render_shared.h"

layout(set = 0, binding = kPostInput0) uniform sampler2D aoIn;
layout(push_constant) uniform Push { PostPush pc; };

layout(location = 0) out vec2 outAo;

const int kRadius = 4;
// exp(−k² / (2 · 2²)) for k = 0 … 4.
const float kGauss[kRadius + 1] = float[](1.0, 0.882, 0.607, 0.325, 0.135);
const float kDepthTolerance = 0.02;  // fraction of the centre's depth

void main() {
  ivec2 size = ivec2(pc.extent.zw);
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec2 centre = texelFetch(aoIn, p, 0).xy;
  if (centre.y <= 0.0) {
    outAo = vec2(1.0, 0.0);
    return;
  }
  ivec2 axis = pc.mode.x == 0u ? ivec2(1, 0) : ivec2(0, 1);
  float invTolerance = 1.0 / (kDepthTolerance * centre.y);
  float sum = centre.x;
  float weights = 1.0;
  for (int k = 1; k <= kRadius; ++k) {
    for (int side = -1; side <= 1; side += 2) {
      vec2 s = texelFetch(aoIn, clamp(p + axis * (side * k), ivec2(0), size - 1), 0).xy;
      float dz = (s.y - centre.y) * invTolerance;
      float w = s.y > 0.0 ? kGauss[k] * max(0.0, 1.0 - dz * dz) : 0.0;
      sum += w * s.x;
      weights += w;
    }
  }
  outAo = vec2(sum / weights, centre.y);
}

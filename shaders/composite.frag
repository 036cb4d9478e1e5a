#version 450
// Final pass: gradient background, resolved scene colour (premultiplied by its coverage) times
// the blurred AO, brought up to full resolution by bilinear filtering (the AO of background
// texels is 1, so silhouettes do not darken their surroundings).
//
// What varies between frames or outputs is a specialization constant, not a push constant: a
// CPU rasteriser (lavapipe) runs both sides of a branch on every pixel, so a run-time switch
// left the sRGB encoding (three pow) and the AO's bilinear fetch in every frame, and the pass
// cost several times a plain full-screen copy.
#include "render_shared.h"

layout(constant_id = kCompositeEncodeSrgb) const bool kEncodeSrgb = false;  // UNORM output
layout(constant_id = kCompositeAo) const bool kAo = true;            // multiply by the AO
layout(constant_id = kCompositeAoOnly) const bool kAoOnly = false;   // debugging: the AO alone

layout(set = 0, binding = kPostInput0) uniform sampler2D sceneColor;  // sRGB view: linear
layout(set = 0, binding = kPostInput1) uniform sampler2D aoTex;       // linear filtering
layout(push_constant) uniform Push { PostPush pc; };

layout(location = 0) out vec4 outColor;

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
  if (kAo && scene.a > 0.0)
    ao = mix(1.0, texture(aoTex, gl_FragCoord.xy / pc.extent.xy).x, pc.ao.z);
  vec3 color = background * (1.0 - scene.a) + scene.rgb * ao;
  if (kAoOnly) color = vec3(ao);
  outColor = vec4(kEncodeSrgb ? encodeSrgb(color) : color, 1.0);
}

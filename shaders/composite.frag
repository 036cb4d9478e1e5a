#version 450
// Final pass: gradient background, resolved scene colour (premultiplied by its coverage) times
// the blurred AO, brought up to full resolution by bilinear filtering (the AO of background
// texels is 1, so silhouettes do not darken their surroundings).
//
// What varies between frames or outputs is a specialization constant, not a push constant: a
// CPU rasteriser (lavapipe) runs both sides of a branch on every pixel, so a run-time switch
// left the sRGB encoding (three pow) and the AO's bilinear fetch in every frame, and the pass
// cost several times a plain full-screen copy.
#include "color.glsl"
#include "render_shared.h"

layout(constant_id = kSpecEncodeSrgb) const bool kEncodeSrgb = false;  // UNORM output
layout(constant_id = kCompositeAo) const bool kAo = true;            // multiply by the AO
layout(constant_id = kCompositeAoOnly) const bool kAoOnly = false;   // debugging: the AO alone

layout(set = 0, binding = kPostInput0) uniform sampler2D sceneColor;  // sRGB view: linear
layout(set = 0, binding = kPostInput1) uniform sampler2D aoTex;       // linear filtering
layout(push_constant) uniform Push { PostPush pc; };

layout(location = 0) out vec4 outColor;

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 scene = texelFetch(sceneColor, pixel, 0);
  vec3 back =
      background(gl_FragCoord.xy, pc.extent.xy, pc.backgroundTop.rgb, pc.backgroundBottom.rgb);
  float ao = 1.0;
  if (kAo && scene.a > 0.0)
    ao = mix(1.0, texture(aoTex, gl_FragCoord.xy / pc.extent.xy).x, pc.ao.z);
  vec3 color = back * (1.0 - scene.a) + scene.rgb * ao;
  if (kAoOnly) color = vec3(ao);
  outColor = vec4(kEncodeSrgb ? encodeSrgb(color) : color, 1.0);
}

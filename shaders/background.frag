#version 450
// The background alone, first in an interactive frame's one pass: the mesh is drawn over it
// there, straight into the output, without a scene image to composite.
#include "color.glsl"
#include "render_shared.h"

layout(constant_id = kSpecEncodeSrgb) const bool kEncodeSrgb = false;  // UNORM output
layout(push_constant) uniform Push { PostPush pc; };

layout(location = 0) out vec4 outColor;

void main() {
  vec3 color =
      background(gl_FragCoord.xy, pc.extent.xy, pc.backgroundTop.rgb, pc.backgroundBottom.rgb);
  outColor = vec4(kEncodeSrgb ? encodeSrgb(color) : color, 1.0);
}

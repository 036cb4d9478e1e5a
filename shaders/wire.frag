#version 450
#include "color.glsl"
#include "render_shared.h"

// As in mesh.frag. Into a UNORM output the blending is then in sRGB space, which makes the
// lines a little stronger, in interactive frames only (swapchains mostly offer sRGB formats).
layout(constant_id = kSpecEncodeSrgb) const bool kEncodeSrgb = false;

layout(push_constant) uniform Push { MeshPush pc; };

layout(location = 0) out vec4 outColor;

void main() {
  outColor = kEncodeSrgb ? vec4(encodeSrgb(pc.wireColor.rgb), pc.wireColor.a) : pc.wireColor;
}

#version 450
// Key + fill lights and a sky/ground ambient in view space; two-sided so open surfaces read
// well from behind.
#include "color.glsl"
#include "render_shared.h"

// Scene pass: false (an sRGB attachment). An interactive frame draws straight into the output,
// which may be UNORM.
layout(constant_id = kSpecEncodeSrgb) const bool kEncodeSrgb = false;

layout(location = 0) in vec3 vViewPos;
layout(location = 1) in vec3 vViewNormal;
layout(location = 2) in vec3 vAlbedo;

layout(location = 0) out vec4 outColor;  // rgb, coverage

const vec3 kKeyDir = vec3(-0.42, 0.62, 0.66);  // upper left, in front
const vec3 kKeyColor = vec3(1.00, 0.96, 0.90);
const vec3 kFillDir = vec3(0.78, -0.08, 0.62);  // right
const vec3 kFillColor = vec3(0.30, 0.36, 0.46);
const vec3 kSky = vec3(0.30, 0.33, 0.38);
const vec3 kGround = vec3(0.16, 0.14, 0.13);

void main() {
  vec3 n = normalize(vViewNormal);
  if (!gl_FrontFacing) n = -n;
  vec3 v = normalize(-vViewPos);
  vec3 key = normalize(kKeyDir);
  vec3 fill = normalize(kFillDir);
  vec3 ambient = mix(kGround, kSky, 0.5 + 0.5 * n.y);
  vec3 diffuse = ambient + kKeyColor * max(dot(n, key), 0.0) + kFillColor * max(dot(n, fill), 0.0);
  // Blinn-Phong with exponent 32 by squaring (pow is slow on a CPU rasteriser).
  float spec = max(dot(n, normalize(key + v)), 0.0);
  spec *= spec;
  spec *= spec;
  spec *= spec;
  spec *= spec;
  spec *= spec;
  vec3 color = vAlbedo * diffuse + 0.16 * kKeyColor * spec;
  outColor = vec4(kEncodeSrgb ? encodeSrgb(color) : color, 1.0);
}

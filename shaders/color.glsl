// Colour helpers shared by the passes that write the output image: the background gradient and
// the sRGB encoding for UNORM outputs.
#ifndef ARAP_COLOR_GLSL
#define ARAP_COLOR_GLSL

vec3 encodeSrgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

// Linear gradient from `top` to `bottom` with a soft vignette that keeps the eye in the middle.
vec3 background(vec2 fragCoord, vec2 extent, vec3 top, vec3 bottom) {
  vec3 color = mix(top, bottom, fragCoord.y / extent.y);
  vec2 c = fragCoord / extent - 0.5;
  return color * (1.0 - 0.25 * dot(c, c));
}

#endif

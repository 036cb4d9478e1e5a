#version 450
// Wireframes (of the rest pose, of the mesh as drawn): edges as a line list, pulled slightly
// towards the camera so that lines on the surface they lie on are not hidden by it.
#include "render_shared.h"

layout(location = 0) in vec3 inPosition;

layout(push_constant) uniform Push { MeshPush pc; };

void main() {
  vec4 p = pc.view * vec4(inPosition, 1.0);
  gl_Position = vec4(pc.proj.x * p.x, pc.proj.y * p.y, pc.proj.z * p.z + pc.proj.w,
                     pc.clipW.x * p.z + pc.clipW.y);
  gl_Position.z -= 5e-4 * gl_Position.w;
}

#version 450
// Mesh pass: positions and normals straight from the (deformed) positions and normals buffers.
#include "render_shared.h"

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in uint inFlag;

layout(push_constant) uniform Push { MeshPush pc; };

layout(location = 0) out vec3 vViewPos;
layout(location = 1) out vec3 vViewNormal;
layout(location = 2) out vec3 vAlbedo;

// Linear colours: clay for free vertices, blue for fixed ones, orange for handles, green for
// the editor's region of interest.
vec3 albedo(uint flag) {
  if (flag == kFlagFixed) return vec3(0.09, 0.22, 0.62);
  if (flag == kFlagHandle) return vec3(0.93, 0.27, 0.03);
  if (flag == kFlagRegion) return vec3(0.24, 0.55, 0.17);
  return vec3(0.58, 0.55, 0.50);
}

void main() {
  vec4 p = pc.view * vec4(inPosition, 1.0);
  vViewPos = p.xyz;
  vViewNormal = mat3(pc.view) * inNormal;  // the view matrix is rigid
  vAlbedo = albedo(inFlag);
  gl_Position = vec4(pc.proj.x * p.x, pc.proj.y * p.y, pc.proj.z * p.z + pc.proj.w,
                     pc.clipW.x * p.z + pc.clipW.y);
}

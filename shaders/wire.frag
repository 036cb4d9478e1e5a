#version 450
#include "render_shared.h"

layout(push_constant) uniform Push { MeshPush pc; };

layout(location = 0) out vec4 outColor;

void main() { outColor = pc.wireColor; }

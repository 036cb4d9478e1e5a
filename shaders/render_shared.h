// Bindings, push-constant blocks and workgroup sizes shared by the renderer's GLSL and C++.
// Only mat4 / vec4 / uvec4 members, so both languages lay the structs out the same way.
#ifndef ARAP_RENDER_SHARED_H
#define ARAP_RENDER_SHARED_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace engine::render::shader {
using uint = std::uint32_t;
using mat4 = glm::mat4;
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
#define ARAP_CONST(type, name, value) inline constexpr type name = value
#else
#define ARAP_CONST(type, name, value) const type name = value
#endif

// Per-vertex flags (one uint per vertex): what the vertex is in the current edit.
ARAP_CONST(uint, kFlagFree, 0u);
ARAP_CONST(uint, kFlagFixed, 1u);
ARAP_CONST(uint, kFlagHandle, 2u);
ARAP_CONST(uint, kFlagRegion, 3u);  // inside the region of interest (editor)

// Vertex normals (normals.comp): positions and normals are #V × 3 floats, tightly packed;
// the vertex → incident-face lists are CSR (offsets[#V + 1], faces[]).
ARAP_CONST(uint, kNormalsGroupSize, 64u);
ARAP_CONST(uint, kNormalsPositions, 0u);
ARAP_CONST(uint, kNormalsTriangles, 1u);
ARAP_CONST(uint, kNormalsFaceOffsets, 2u);
ARAP_CONST(uint, kNormalsFaces, 3u);
ARAP_CONST(uint, kNormalsOut, 4u);

// Post passes (SSAO, blur, composite): one set layout with three combined image samplers.
ARAP_CONST(uint, kPostInput0, 0u);  // SSAO: unused; blur: AO in; composite: scene colour
ARAP_CONST(uint, kPostInput1, 1u);  // composite: blurred AO
ARAP_CONST(uint, kPostDepth, 2u);   // the multisampled depth buffer (1: background)

// Specialization constants (bool each). Every fragment shader that can write the output image
// (composite, background, mesh, wireframe) has the first: the output is UNORM, so the shader
// encodes sRGB. The others are the composite pass's.
ARAP_CONST(uint, kSpecEncodeSrgb, 0u);
ARAP_CONST(uint, kCompositeAo, 1u);      // multiply the scene by the blurred AO
ARAP_CONST(uint, kCompositeAoOnly, 2u);  // debugging: show the AO alone

struct NormalsPush {
  uvec4 counts;  // x: #V
};

// Mesh pass. Clip space from view space: (p00 x, p11 y, p22 z + p32, w), proj = (p00, p11,
// p22, p32); the y flip is in p11. w = clipW.x z + clipW.y: −z for a perspective camera (then a
// depth-buffer value d is at view distance p32 / (d + p22)), 1 for an orthographic one.
struct MeshPush {
  mat4 view;
  vec4 proj;
  vec4 wireColor;  // wireframes: linear rgb, alpha
  vec4 clipW;      // (−1, 0) perspective, (0, 1) orthographic; z, w unused
};

struct PostPush {
  vec4 proj;              // as in MeshPush
  vec4 extent;            // full width, height, AO width, height (pixels)
  vec4 ao;                // radius, bias (view units), strength, unused
  vec4 backgroundTop;     // linear rgb
  vec4 backgroundBottom;  // linear rgb
  uvec4 mode;             // x: blur axis (0 horizontal, 1 vertical)
};

#ifdef __cplusplus
}  // namespace engine::render::shader
#endif
#undef ARAP_CONST
#endif

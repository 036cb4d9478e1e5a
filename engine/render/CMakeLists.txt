# Camera math alone (no Vulkan): shared with the window-free editor core.
add_library(arap_camera STATIC camera.cpp)
target_include_directories(arap_camera PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(arap_camera PUBLIC arap_core glm::glm PRIVATE arap_warnings)
target_compile_definitions(arap_camera PUBLIC GLM_FORCE_DEPTH_ZERO_TO_ONE)

# The renderer: mesh pass with MSAA, SSAO + blur, composite; offscreen readback and PNG.
add_library(arap_render STATIC
  image.cpp
  offscreen.cpp
  png.cpp
  render_mesh.cpp
  renderer.cpp
  renderer_setup.cpp)
target_include_directories(arap_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(arap_render
  PUBLIC arap_gpu arap_camera glm::glm PkgConfig::STB
  PRIVATE arap_warnings)
target_compile_definitions(arap_render PUBLIC GLM_FORCE_DEPTH_ZERO_TO_ONE)
target_precompile_headers(arap_render PRIVATE <vulkan/vulkan_raii.hpp>)
arap_embed_shaders(TARGET arap_render SOURCES
  ${PROJECT_SOURCE_DIR}/shaders/normals.comp
  ${PROJECT_SOURCE_DIR}/shaders/normals_texel.comp
  ${PROJECT_SOURCE_DIR}/shaders/mesh.vert
  ${PROJECT_SOURCE_DIR}/shaders/mesh.frag
  ${PROJECT_SOURCE_DIR}/shaders/wire.vert
  ${PROJECT_SOURCE_DIR}/shaders/wire.frag
  ${PROJECT_SOURCE_DIR}/shaders/fullscreen.vert
  ${PROJECT_SOURCE_DIR}/shaders/ssao.frag
  ${PROJECT_SOURCE_DIR}/shaders/blur.frag
  ${PROJECT_SOURCE_DIR}/shaders/composite.frag
  ${PROJECT_SOURCE_DIR}/shaders/background.frag)

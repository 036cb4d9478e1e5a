# The Vulkan layer (context, buffers, pipelines, timestamps) and the GPU local step.
add_library(arap_gpu STATIC
  context.cpp
  buffer.cpp
  pipeline.cpp
  timestamps.cpp
  device_mesh.cpp
  gpu_local_step.cpp
  backend_policy.cpp)
target_include_directories(arap_gpu PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(arap_gpu PUBLIC arap_core Vulkan::Vulkan PRIVATE arap_warnings)
# vulkan_raii.hpp dominates the compile time of every file that includes it.
target_precompile_headers(arap_gpu PRIVATE <vulkan/vulkan_raii.hpp>)
arap_embed_shaders(TARGET arap_gpu SOURCES
  ${PROJECT_SOURCE_DIR}/shaders/arap_rotations_spokes.comp
  ${PROJECT_SOURCE_DIR}/shaders/arap_rotations_rims.comp
  ${PROJECT_SOURCE_DIR}/shaders/arap_rotations_elements.comp
  ${PROJECT_SOURCE_DIR}/shaders/arap_rhs.comp)

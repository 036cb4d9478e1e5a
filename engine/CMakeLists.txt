# Vulkan layer (gpu/), renderer (render/), editor (ui/) and the executables (apps/).
if(ARAP_HAVE_VULKAN)
  include(Shaders)
  add_subdirectory(gpu)
  add_subdirectory(render)
  add_subdirectory(ui)
endif()
add_subdirectory(apps)

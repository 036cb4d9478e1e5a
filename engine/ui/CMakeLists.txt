# The editor: tools, undo, replay scripts, panels, window and swapchain (`arap edit`).
find_package(glfw3 3.3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

# Window-free pieces, also linked by the unit tests: neither GLFW nor Vulkan (keys.hpp has the
# key codes, arap_camera the camera math).
add_library(arap_ui_core STATIC
  camera_control.cpp
  distortion.cpp
  edit_session.cpp
  edit_state.cpp
  profile.cpp
  recovery.cpp
  script.cpp
  selection.cpp
  slice.cpp
  solver_driver.cpp
  toolbox_sections.cpp
  tools.cpp)
target_include_directories(arap_ui_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(arap_ui_core
  PUBLIC arap_io arap_camera glm::glm nlohmann_json::nlohmann_json
  PRIVATE arap_warnings)
target_compile_definitions(arap_ui_core PUBLIC GLM_FORCE_DEPTH_ZERO_TO_ONE)

add_library(arap_ui STATIC
  editor_app.cpp
  editor_frame.cpp
  editor_files.cpp
  editor_input.cpp
  editor_slice.cpp
  file_browser.cpp
  imgui_input.cpp
  panels.cpp
  presenter.cpp
  viewport_overlay.cpp
  swapchain.cpp)
target_link_libraries(arap_ui
  PUBLIC arap_ui_core arap_render arap_gpu
  PRIVATE arap_warnings glfw PkgConfig::IMGUI Vulkan::Vulkan nlohmann_json::nlohmann_json)
target_precompile_headers(arap_ui PRIVATE <vulkan/vulkan_raii.hpp>)
# libimgui.a calls the Vulkan loader directly, but the loader comes first on the link line and
# --as-needed (Debian's default) would drop it before the archive asks for it.
target_link_options(arap_ui INTERFACE "LINKER:--no-as-needed")

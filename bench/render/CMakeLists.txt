# trace_timeline: draws a trace file (`--trace`) as a PNG timeline, for the README's picture.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI_FONT REQUIRED IMPORTED_TARGET imgui)
add_executable(trace_timeline trace_timeline.cpp)
target_link_libraries(trace_timeline PRIVATE arap_render arap_warnings nlohmann_json::nlohmann_json
                                             PkgConfig::IMGUI_FONT)

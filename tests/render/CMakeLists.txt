# Renderer tests: camera math, validation-clean frames, golden images, `arap render` errors.
add_executable(render_tests background_cache_test.cpp camera_test.cpp frame_quality_test.cpp
                            image_compare.cpp render_test.cpp cli_render_test.cpp)
target_link_libraries(render_tests PRIVATE arap_render arap_io arap_warnings GTest::gtest_main
                                           nlohmann_json::nlohmann_json)
target_compile_definitions(render_tests PRIVATE
  ARAP_SHARED_DIR="${ARAP_SHARED_DIR}"
  ARAP_CLI="$<TARGET_FILE:arap>"
  ARAP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_precompile_headers(render_tests PRIVATE <vulkan/vulkan_raii.hpp>)
add_dependencies(render_tests arap)
gtest_discover_tests(render_tests PROPERTIES LABELS render DISCOVERY_TIMEOUT 60)

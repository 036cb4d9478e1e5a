# GPU tests: they run on whatever Vulkan device there is (lavapipe on CI) with validation on,
# and skip when there is none.
file(GLOB ARAP_GPU_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(gpu_tests ${ARAP_GPU_TEST_SOURCES})
target_link_libraries(gpu_tests PRIVATE arap_gpu arap_io arap_warnings GTest::gtest_main)
target_include_directories(gpu_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# test_support.hpp names the CLI; these tests do not run it.
if(TARGET arap)
  set(ARAP_GPU_TESTS_CLI $<TARGET_FILE:arap>)
endif()
target_compile_definitions(gpu_tests PRIVATE ARAP_SHARED_DIR="${ARAP_SHARED_DIR}"
                                             ARAP_CLI="${ARAP_GPU_TESTS_CLI}")
target_precompile_headers(gpu_tests PRIVATE <vulkan/vulkan_raii.hpp>)
gtest_discover_tests(gpu_tests PROPERTIES LABELS gpu DISCOVERY_TIMEOUT 60)

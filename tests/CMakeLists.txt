include(GoogleTest)

# Where the shared meshes, scenarios and references live (beside the checkout).
set(ARAP_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared CACHE PATH "Folder with meshes/, scenarios/, reference/")

file(GLOB ARAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/arap/*.cpp)
add_executable(arap_tests ${ARAP_TEST_SOURCES})
target_link_libraries(arap_tests PRIVATE arap_io arap_warnings GTest::gtest_main GTest::gmock)
target_compile_definitions(arap_tests PRIVATE
  ARAP_SHARED_DIR="${ARAP_SHARED_DIR}"
  ARAP_CLI="$<TARGET_FILE:arap>")
target_include_directories(arap_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(arap_tests arap)
gtest_discover_tests(arap_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Each part's tests where its library was built (the Vulkan parts need a Vulkan SDK).
foreach(part gpu render ui)
  if(TARGET arap_${part})
    add_subdirectory(${part})
  endif()
endforeach()
# The GPU tests run the tool too (gpu_fallback_test.cpp).
if(TARGET gpu_tests AND TARGET arap)
  add_dependencies(gpu_tests arap)
endif()

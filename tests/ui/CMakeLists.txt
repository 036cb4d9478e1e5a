# Editor tests: tools, undo and scripts without a window; replays of `arap edit` in a window
# (under Xvfb when DISPLAY is unset; see editor_support.hpp).
add_executable(ui_tests tools_test.cpp undo_test.cpp script_test.cpp solver_driver_test.cpp
                        camera_control_test.cpp distortion_test.cpp edit_replay_test.cpp
                        edit_panels_test.cpp imgui_input_test.cpp edit_session_test.cpp
                        brush_test.cpp edit_tools_replay_test.cpp
                        recovery_test.cpp edit_recovery_test.cpp edit_memory_test.cpp
                        converge_replay_test.cpp toolbox_sections_test.cpp
                        volume_planar_edit_test.cpp slice_test.cpp slice_replay_test.cpp)
target_link_libraries(ui_tests PRIVATE arap_ui_core arap_ui arap_render arap_warnings
                                       GTest::gtest_main PkgConfig::IMGUI)
target_compile_definitions(ui_tests PRIVATE
  ARAP_SHARED_DIR="${ARAP_SHARED_DIR}"
  ARAP_CLI="$<TARGET_FILE:arap>"
  ARAP_UI_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
target_include_directories(ui_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(ui_tests arap)
gtest_discover_tests(ui_tests PROPERTIES LABELS ui DISCOVERY_TIMEOUT 60)

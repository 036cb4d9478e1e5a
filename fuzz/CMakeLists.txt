# Fuzz targets for the mesh readers, the scenario parser and the editor's replay scripts.
#
# In every build: fuzz_replay, and one CTest test per target replaying fuzz/regressions/TARGET/
# (every input that ever broke a target). With -DARAP_FUZZ=ON (clang only) the whole tree is built
# with ASan + UBSan + coverage for libFuzzer and one fuzz_TARGET executable per target is added;
# fuzz/run.sh runs them. See the README's "Fuzzing" section.

add_library(arap_fuzz_targets STATIC targets.cpp)
target_link_libraries(arap_fuzz_targets PUBLIC arap_io PRIVATE arap_warnings)
# The script parser lives with the editor, but needs nothing of it but JSON: it is compiled here
# on its own, so that builds without Vulkan fuzz and replay it too.
set(ARAP_SCRIPT_SOURCE ${PROJECT_SOURCE_DIR}/engine/ui/script.cpp)
if(EXISTS ${ARAP_SCRIPT_SOURCE})
  target_sources(arap_fuzz_targets PRIVATE ${ARAP_SCRIPT_SOURCE})
  target_include_directories(arap_fuzz_targets PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(arap_fuzz_targets PRIVATE ARAP_FUZZ_SCRIPT=1)
  target_link_libraries(arap_fuzz_targets PRIVATE nlohmann_json::nlohmann_json)
  find_path(ARAP_GLFW_INCLUDE_DIR GLFW/glfw3.h)
  if(ARAP_GLFW_INCLUDE_DIR)  # only for key codes, where script.cpp still takes them from GLFW
    target_include_directories(arap_fuzz_targets SYSTEM PRIVATE ${ARAP_GLFW_INCLUDE_DIR})
  endif()
  set(ARAP_FUZZ_TARGETS obj ply off stl medit gmsh tetgen scenario script)
else()
  set(ARAP_FUZZ_TARGETS obj ply off stl medit gmsh tetgen scenario)
endif()

add_executable(fuzz_replay replay.cpp)
target_link_libraries(fuzz_replay PRIVATE arap_fuzz_targets arap_warnings)

if(ARAP_BUILD_TESTS)
  foreach(target ${ARAP_FUZZ_TARGETS})
    set(folder ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
    if(EXISTS ${folder})
      add_test(NAME fuzz_regressions_${target} COMMAND fuzz_replay ${target} ${folder})
      set_tests_properties(fuzz_regressions_${target} PROPERTIES LABELS unit TIMEOUT 120
        ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
    endif()
  endforeach()
endif()

if(ARAP_FUZZ)
  add_executable(fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE arap_io arap_warnings)
  add_custom_target(fuzz_all DEPENDS fuzz_make_seeds)
  foreach(target ${ARAP_FUZZ_TARGETS})
    add_executable(fuzz_${target} fuzz_target.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE ARAP_FUZZ_TARGET="${target}")
    target_link_libraries(fuzz_${target} PRIVATE arap_fuzz_targets arap_warnings)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${target})
  endforeach()
endif()

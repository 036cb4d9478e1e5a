# Loading, deforming and reporting a scenario, and choosing the local step by name: shared by the
# CLI and the Python module.
add_library(arap_apps STATIC backend.cpp deform_job.cpp deform_report.cpp)
target_include_directories(arap_apps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(arap_apps PUBLIC arap_io PRIVATE arap_warnings nlohmann_json::nlohmann_json)
if(TARGET arap_gpu)
  target_compile_definitions(arap_apps PRIVATE ARAP_WITH_GPU=1)
  target_link_libraries(arap_apps PRIVATE arap_gpu)
endif()

add_executable(arap cli_main.cpp cmd_deform.cpp cmd_check.cpp cmd_bench.cpp cmd_example.cpp
                    cmd_tetrahedralize.cpp)
target_link_libraries(arap PRIVATE arap_apps arap_io arap_warnings CLI11::CLI11
                                   nlohmann_json::nlohmann_json)
if(TARGET arap_gpu)
  target_compile_definitions(arap PRIVATE ARAP_WITH_GPU=1)
  target_link_libraries(arap PRIVATE arap_gpu)
endif()
if(TARGET arap_render)
  target_sources(arap PRIVATE cmd_render.cpp)
  target_compile_definitions(arap PRIVATE ARAP_WITH_RENDER=1)
  target_link_libraries(arap PRIVATE arap_render)
endif()
if(TARGET arap_ui)
  target_sources(arap PRIVATE cmd_edit.cpp)
  target_compile_definitions(arap PRIVATE ARAP_WITH_EDITOR=1)
  target_link_libraries(arap PRIVATE arap_ui)
endif()

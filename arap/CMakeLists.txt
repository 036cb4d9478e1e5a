# The deformation library. It never includes Vulkan, GLFW or ImGui.
file(GLOB ARAP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(arap_core STATIC ${ARAP_SOURCES})
target_include_directories(arap_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(arap_core
  PUBLIC Eigen3::Eigen
  PRIVATE arap_warnings Threads::Threads nlohmann_json::nlohmann_json
          tinyobjloader::tinyobjloader assimp::assimp
          meshoptimizer::meshoptimizer)
if(ARAP_HAVE_CHOLMOD)
  target_link_libraries(arap_core PRIVATE cholmod_lib)
endif()

# The deformation library, in two parts. It never includes Vulkan, GLFW or ImGui.
#   arap_core (src/core): the solver — model, local step, global step, session, multires —
#                         with no file formats (it writes only its own trace, as JSON).
#   arap_io   (src/io):   mesh readers and writers (tinyobjloader, assimp, its own PLY/OFF),
#                         the scenario format (JSON), mesh checks and generators.
file(GLOB ARAP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
add_library(arap_core STATIC ${ARAP_CORE_SOURCES})
target_include_directories(arap_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/core)
target_link_libraries(arap_core
  PUBLIC Eigen3::Eigen
  PRIVATE arap_warnings Threads::Threads nlohmann_json::nlohmann_json
          meshoptimizer::meshoptimizer)
if(ARAP_HAVE_CHOLMOD)
  target_link_libraries(arap_core PRIVATE cholmod_lib)
endif()

file(GLOB ARAP_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp)
add_library(arap_io STATIC ${ARAP_IO_SOURCES})
target_include_directories(arap_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/io)
target_link_libraries(arap_io
  PUBLIC arap_core
  PRIVATE arap_warnings nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader
          assimp::assimp)

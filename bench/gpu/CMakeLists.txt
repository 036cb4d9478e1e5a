# gpu_bench: the local step on the GPU, the CPU (thread pool) and a scalar single-thread loop, and
# whole iterations, printed as JSON.
if(NOT DEFINED ARAP_SHARED_DIR)
  set(ARAP_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared)
endif()
add_executable(gpu_bench gpu_bench.cpp)
target_link_libraries(gpu_bench PRIVATE arap_gpu arap_io arap_warnings nlohmann_json::nlohmann_json)
target_compile_definitions(gpu_bench PRIVATE ARAP_SHARED_DIR="${ARAP_SHARED_DIR}")

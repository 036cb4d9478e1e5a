cmake_minimum_required(VERSION 3.25)
project(arap_editor LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ARAP_BUILD_TESTS "Build the tests" ON)
option(ARAP_BUILD_BENCH "Build the benchmarks" ON)

if(ARAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Instruction set for every target. With AVX2 and FMA (x86-64-v3: Haswell, Zen and later) the
# local step's loops and Eigen's small-matrix algebra run about a third fewer instructions
# (measured at indorelax). AUTO takes x86-64-v3 when the machine that configures the build has
# it, so a build runs where it was built; NONE leaves the compiler's default (any x86-64), and
# any other value is passed to -march. Every target gets the same flag: Eigen's alignment
# depends on it, so objects built with different ones must not be linked together.
set(ARAP_ARCH AUTO CACHE STRING "-march for every target: AUTO, NONE or a -march value")
set(arap_march ${ARAP_ARCH})
if(arap_march STREQUAL "AUTO")
  set(arap_march NONE)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    try_run(arap_cpu_run arap_cpu_compiled SOURCE_FROM_CONTENT cpu_check.cpp
            "int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1; }")
    if(arap_cpu_compiled AND arap_cpu_run EQUAL 0)
      set(arap_march x86-64-v3)
    endif()
  endif()
endif()
if(NOT arap_march STREQUAL "NONE")
  add_compile_options(-march=${arap_march})
endif()
message(STATUS "arap: -march=${arap_march}")

# libFuzzer targets (fuzz/): clang only; everything is instrumented for coverage and sanitized.
option(ARAP_FUZZ "Build the libFuzzer targets in fuzz/ (clang, ASan + UBSan)" OFF)
if(ARAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ARAP_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only; third-party headers come in as SYSTEM includes.
add_library(arap_warnings INTERFACE)
target_compile_options(arap_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Dependencies)
include(Python)

add_subdirectory(arap)
add_subdirectory(engine)

if(ARAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(fuzz)
if(ARAP_BUILD_PYTHON)
  add_subdirectory(python)
endif()

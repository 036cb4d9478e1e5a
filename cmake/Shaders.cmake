# arap_embed_shaders(TARGET <target> SOURCES <file.comp|.vert|.frag>...)
# Compiles each GLSL file with glslc at build time into <binary dir>/shaders/<file>.inc, a
# uint32_t initializer list that C++ includes as `#include "shaders/<file>.inc"`. The
# shaders/ folder is on glslc's include path so GLSL and C++ can share headers.
function(arap_embed_shaders)
  cmake_parse_arguments(ARG "" "TARGET" "SOURCES" ${ARGN})
  set(out_dir ${CMAKE_BINARY_DIR}/generated/shaders)
  file(MAKE_DIRECTORY ${out_dir})
  set(outputs)
  foreach(src ${ARG_SOURCES})
    get_filename_component(abs ${src} ABSOLUTE)
    get_filename_component(name ${src} NAME)
    set(out ${out_dir}/${name}.inc)
    add_custom_command(
      OUTPUT ${out}
      COMMAND Vulkan::glslc --target-env=vulkan1.2 -O -mfmt=num
              -I ${PROJECT_SOURCE_DIR}/shaders -MD -MF ${out}.d -o ${out} ${abs}
      DEPENDS ${abs}
      DEPFILE ${out}.d
      COMMENT "glslc ${name}"
      VERBATIM)
    list(APPEND outputs ${out})
  endforeach()
  target_sources(${ARG_TARGET} PRIVATE ${outputs})
  target_include_directories(${ARG_TARGET} PRIVATE ${CMAKE_BINARY_DIR}/generated
                                                   ${PROJECT_SOURCE_DIR}/shaders)
endfunction()

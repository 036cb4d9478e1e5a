# Benchmarks that print figures. The CPU figures come from `arap bench`; the GPU and render
# benchmarks live in their own folders when the Vulkan parts are built.
foreach(part gpu render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt AND TARGET arap_${part})
    add_subdirectory(${part})
  endif()
endforeach()

# drag_follow: how close a drag leaves the pose to the converged one, and how fast it gets there.
add_subdirectory(drag)

# The CGAL peer benchmark, only where CGAL is installed (it is no dependency of the project).
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_subdirectory(cgal)
endif()

# drag_follow: a drag without the editor (targets moved in frames of a few iterations each), then
# the distance to the converged pose after the release, iteration by iteration.
add_executable(drag_follow drag_follow.cpp)
target_link_libraries(drag_follow PRIVATE arap_io arap_core arap_warnings CLI11::CLI11)

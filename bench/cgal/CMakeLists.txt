# cgal_peer: arap against CGAL's Surface_mesh_deformation on the bend rule, in one process.
# Optional: bench/CMakeLists.txt adds this folder only when CGAL (Debian's libcgal-dev, header
# only) is found. CGAL's headers come in through its imported target, so as SYSTEM includes.
add_executable(cgal_peer cgal_peer.cpp cgal_deformation.cpp)
target_link_libraries(cgal_peer PRIVATE arap_io arap_warnings CGAL::CGAL CLI11::CLI11
                                        nlohmann_json::nlohmann_json)
# CGAL picks Eigen for its default solver and rotation traits only when told Eigen is there;
# Eigen itself comes with arap_core (through arap_io).
target_compile_definitions(cgal_peer PRIVATE CGAL_EIGEN3_ENABLED)

#pragma once
// Generators: the project's default mesh (so the tools work without downloaded data) and the
// bend rule the shared scenarios follow. The CLI's `example` and `bench` use them; so do tests.
#include "arap/mesh.hpp"
#include "arap/scenario.hpp"

namespace arap {

/// The "bend" rule of the shared scenarios: with a the longest bounding-box axis and b the
/// second, fix the vertices with x_a ≤ min_a + fraction·extent_a; the handle is those with
/// x_a ≥ max_a − fraction·extent_a, moved 25 % of extent_a along +b and turned `degrees` about
/// e_a × e_b through its centroid.
Scenario makeBendScenario(const Mesh& mesh, double fraction = 0.1, double degrees = 40.0);

/// The project's own default mesh: a capped tube along x (length 2, radius 0.25), made here
/// so that the tools work without any downloaded data.
Mesh makeTube(int segments = 64, int sides = 24);

/// A tetrahedral bar: the box [-1, 1] × [-0.125, 0.125]² (the default tube's length and width)
/// cut into nx × ny × nz equal cells, each split into 6 positively oriented tetrahedra around
/// its diagonal from the lowest corner to the highest (the same split in every cell, so faces
/// match between neighbours). Vertices are numbered x fastest, then y, then z; the triangles are
/// the boundary surface.
Mesh makeTetBar(int nx = 32, int ny = 4, int nz = 4);

/// A flat L in the plane z = 0: the arm [0, 2] × [0, 0.5] and the leg [0, 0.5] × [0.5, 2], cut
/// into square cells of side 2 / `cells` (a multiple of 4), each split into two triangles facing
/// +z. Vertices are numbered row by row (x fastest).
Mesh makePlanarL(int cells = 32);

}  // namespace arap

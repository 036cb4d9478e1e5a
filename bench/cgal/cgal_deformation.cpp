#include "cgal_deformation.hpp"

#include <cassert>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_deformation.h>

namespace cgal_peer {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using HalfedgeIndex = SurfaceMesh::Halfedge_index;

// A model of CGAL's SurfaceMeshDeformationWeights: the weight of a halfedge is arap's w_ij for
// its two end vertices (symmetric, so both halfedges of an edge carry the same weight). CGAL
// then assembles L_ij = w_ij + w_ji = 2 w_ij and the right-hand side with the same factor,
// which leaves the solution unchanged, and its energy Σ_i Σ_j w_ij ‖…‖² is arap's.
class ArapWeights {
 public:
  ArapWeights() = default;
  explicit ArapWeights(const arap::ArapModel* model) : model_(model) {}

  template <class VertexPointMap>
  double operator()(HalfedgeIndex h, const SurfaceMesh& mesh, VertexPointMap) const {
    const auto i = static_cast<std::uint32_t>(mesh.target(h).idx());
    const auto j = static_cast<std::uint32_t>(mesh.source(h).idx());
    const std::uint32_t entry = model_->topology.find(i, j);
    assert(entry != std::numeric_limits<std::uint32_t>::max());
    return model_->edgeWeights[entry];
  }

 private:
  const arap::ArapModel* model_ = nullptr;
};

using Deformation = CGAL::Surface_mesh_deformation<SurfaceMesh, CGAL::Default, CGAL::Default,
                                                   CGAL::ORIGINAL_ARAP, ArapWeights>;

}  // namespace

struct CgalDeformation::State {
  SurfaceMesh mesh;  // referenced by `deformation`: declared first, destroyed last
  std::unique_ptr<Deformation> deformation;
};

CgalDeformation::CgalDeformation(std::unique_ptr<State> state) : state_(std::move(state)) {}
CgalDeformation::~CgalDeformation() = default;

arap::Result<std::unique_ptr<CgalDeformation>> CgalDeformation::create(
    const arap::ArapModel& model, const arap::Constraints& constraints) {
  auto state = std::make_unique<State>();
  SurfaceMesh& mesh = state->mesh;
  const arap::Positions& rest = model.rest.positions;
  const auto n = static_cast<std::size_t>(rest.rows());
  mesh.reserve(static_cast<SurfaceMesh::size_type>(n),
               static_cast<SurfaceMesh::size_type>(3 * model.rest.faceCount() / 2),
               static_cast<SurfaceMesh::size_type>(model.rest.faceCount()));
  // Surface_mesh numbers vertices in insertion order, so CGAL's vertex k is arap's vertex k.
  for (Eigen::Index k = 0; k < rest.rows(); ++k)
    mesh.add_vertex(Kernel::Point_3(rest(k, 0), rest(k, 1), rest(k, 2)));
  const arap::Triangles& t = model.rest.triangles;
  for (Eigen::Index f = 0; f < t.rows(); ++f) {
    const auto face =
        mesh.add_face(SurfaceMesh::Vertex_index(t(f, 0)), SurfaceMesh::Vertex_index(t(f, 1)),
                      SurfaceMesh::Vertex_index(t(f, 2)));
    if (face == SurfaceMesh::null_face())
      return arap::makeError("CGAL's Surface_mesh refuses face " + std::to_string(f) +
                             " (non-manifold edge or vertex)");
  }

  state->deformation =
      std::make_unique<Deformation>(mesh, CGAL::get_initialized_vertex_index_map(mesh),
                                    CGAL::get_initialized_halfedge_index_map(mesh),
                                    get(CGAL::vertex_point, mesh), ArapWeights(&model));
  Deformation& d = *state->deformation;
  // Region of interest in vertex order: CGAL's internal ids then equal the vertex ids.
  d.insert_roi_vertices(mesh.vertices().begin(), mesh.vertices().end());
  const std::vector<std::uint8_t> constrained = constraints.constrainedMask(n);
  arap::Positions targets = rest;
  constraints.applyTargets(rest, targets);
  auto vertex = [](std::size_t k) {
    return SurfaceMesh::Vertex_index(static_cast<SurfaceMesh::size_type>(k));
  };
  for (std::size_t k = 0; k < n; ++k)
    if (constrained[k]) d.insert_control_vertex(vertex(k));
  // All control vertices first: the first target then sets up CGAL's region of solution once.
  for (std::size_t k = 0; k < n; ++k) {
    if (!constrained[k]) continue;
    const auto row = static_cast<Eigen::Index>(k);
    d.set_target_position(vertex(k),
                          Kernel::Point_3(targets(row, 0), targets(row, 1), targets(row, 2)));
  }
  return std::unique_ptr<CgalDeformation>(new CgalDeformation(std::move(state)));
}

bool CgalDeformation::preprocess() {
  return state_->deformation->preprocess();
}

void CgalDeformation::iterate(unsigned count) {
  state_->deformation->deform(count, 0.0);
}

arap::Positions CgalDeformation::positions() const {
  const SurfaceMesh& mesh = state_->mesh;
  arap::Positions out(static_cast<Eigen::Index>(mesh.number_of_vertices()), 3);
  for (const auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    const auto row = static_cast<Eigen::Index>(v.idx());
    out(row, 0) = p.x();
    out(row, 1) = p.y();
    out(row, 2) = p.z();
  }
  return out;
}

}  // namespace cgal_peer

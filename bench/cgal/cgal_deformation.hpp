#pragma once
// CGAL's Surface_mesh_deformation set up on an arap model and its constraints, behind a small
// interface so that only cgal_deformation.cpp includes CGAL.
#include <memory>

#include "arap/constraints.hpp"
#include "arap/mesh.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"

namespace cgal_peer {

/// ORIGINAL_ARAP with CGAL's default solver (Eigen's SparseLU, COLAMD ordering) and its default
/// closest-rotation traits. Each halfedge between i and j gets arap's w_ij (model.edgeWeights),
/// so CGAL's system and energy are arap's `spokes` ones. The whole mesh is the region of interest;
/// the constrained vertices are its control vertices, with the targets Constraints::applyTargets
/// gives. One CGAL iteration is a global solve followed by a rotation fit, from identity rotations.
class CgalDeformation {
 public:
  /// Builds CGAL's halfedge mesh from model.rest in the same vertex order. Fails, naming the face,
  /// when CGAL refuses one (a non-manifold edge or vertex). The model must outlive the object.
  static arap::Result<std::unique_ptr<CgalDeformation>> create(
      const arap::ArapModel& model, const arap::Constraints& constraints);
  ~CgalDeformation();
  CgalDeformation(const CgalDeformation&) = delete;
  CgalDeformation& operator=(const CgalDeformation&) = delete;

  /// CGAL's preprocess(): assembles the Laplacian and factors it. False when it fails.
  bool preprocess();
  /// `count` more iterations: deform(count, 0), which continues from the last positions and
  /// rotations and applies no energy test.
  void iterate(unsigned count);
  /// The current positions (#V by 3), in the model's vertex order.
  arap::Positions positions() const;

 private:
  struct State;
  explicit CgalDeformation(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace cgal_peer

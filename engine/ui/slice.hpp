#pragma once
// The editor's slice of a volume: an axis-aligned plane that cuts away the tets in front of it,
// so that the deformed interior shows as a cut solid. What is drawn (and picked) is the
// boundary of the tets kept: every face of a kept tet that no other kept tet shares, facing out.
// Plain data in and out; no window or GPU here.
#include <cstdint>
#include <span>
#include <vector>

#include "arap/mesh.hpp"
#include "engine/render/camera.hpp"

namespace engine::ui {

/// How the faces of a tet mesh join, made once per mesh in O(#T log #T).
struct TetFaces {
  static constexpr std::int32_t kOpen = -1;        // on the mesh's boundary (or non-manifold)
  static constexpr std::int32_t kDegenerate = -2;  // a repeated vertex: never drawn
  /// #T × 4: for face k of tet t (the face opposite corner k), the tet across it, or kOpen or
  /// kDegenerate. A face shared by more than two tets counts as open in each of them.
  std::vector<std::int32_t> across;
  /// #T: the tet is negatively oriented in the rest pose, so its faces are turned round to face
  /// out (as arap::boundarySurface turns them).
  std::vector<std::uint8_t> reversed;
};

TetFaces buildTetFaces(const arap::Positions& rest, const arap::Tetrahedra& tetrahedra);

/// The plane `axis` = at (world units); the side the plane's normal points to is cut away. The
/// normal is +axis, or −axis when `flip` is set.
struct SlicePlane {
  int axis = 2;  // 0 x, 1 y, 2 z
  bool flip = false;
  double at = 0;
  /// The point lies behind the plane (kept): coordinate below `at` for +axis, above for −axis.
  bool behind(double coordinate) const { return flip ? coordinate > at : coordinate < at; }
};

/// The plane a slice starts with in this view: across the axis closest to the view direction,
/// its normal towards the eye (so the near half goes and the cut faces the camera), through the
/// middle of `bounds`.
SlicePlane facingPlane(const render::Camera& camera, const render::Bounds& bounds);

/// #T mask: 1 for the tets whose centroid in `positions` (#V by 3) lies behind the plane. O(#T).
std::vector<std::uint8_t> tetsBehind(const arap::Positions& positions,
                                     const arap::Tetrahedra& tetrahedra, const SlicePlane& plane);

/// The outward boundary of the tets with kept[t] set (#T): each face of a kept tet whose
/// neighbour across it is missing or not kept, in tet order, oriented as arap::boundarySurface
/// orients the mesh's own. O(#T). `cutFaces`, when given, receives how many of them the cut
/// made (faces with a neighbour that was cut away), the rest being the mesh's own boundary.
arap::Triangles keptBoundary(const arap::Tetrahedra& tetrahedra, const TetFaces& faces,
                             std::span<const std::uint8_t> kept, std::size_t* cutFaces = nullptr);

/// The editor's slice state for one mesh: the plane, the tets it keeps in the current pose and
/// their boundary, rebuilt only when that set changes (the faces depend on nothing else).
class Slice {
 public:
  /// For a new mesh: off, the adjacency dropped (made again by the first update that needs it).
  void reset(const arap::Mesh& rest);
  /// Only a volume can be sliced.
  bool available() const { return available_; }
  bool on() const { return on_; }
  /// Switches it on (a volume only) with `plane`, or off.
  void setOn(bool on, const SlicePlane& plane = {});
  const SlicePlane& plane() const { return plane_; }
  void setPlane(const SlicePlane& plane);
  /// Classifies the tets of `rest` (the mesh given to reset) in `pose`; true when the kept set,
  /// and so faces(), changed, which the first update after a switch always counts as.
  bool update(const arap::Mesh& rest, const arap::Positions& pose);
  /// The kept tets' boundary (empty while off).
  const arap::Triangles& faces() const { return faces_; }
  std::size_t keptCount() const { return keptCount_; }
  std::size_t cutFaceCount() const { return cutFaces_; }

 private:
  bool available_ = false;
  TetFaces adjacency_;  // empty until the first update while on
  bool on_ = false;
  bool stale_ = true;  // switched since the last update: faces() must be made again
  SlicePlane plane_;
  std::vector<std::uint8_t> kept_;
  std::size_t keptCount_ = 0;
  std::size_t cutFaces_ = 0;
  arap::Triangles faces_;
};

}  // namespace engine::ui

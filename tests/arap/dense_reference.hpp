#pragma once
// An independent, dense ARAP reference for small meshes, written from the definitions (libigl's
// arap_precomputation / arap_solve) rather than from the library's code: rotation groups of
// weighted edges, SVD rotation fits, a dense Laplacian and an LDLT solve. Slow and plain on
// purpose; tests compare the library's sparse, parallel, warm-started solver against it.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "arap/constraints.hpp"
#include "arap/mesh.hpp"

namespace test {

struct WeightedEdge {
  std::uint32_t a, b;
  double w;
};

/// E = Σ_g Σ_{(a,b,w)∈g} w ‖(x_a − x_b) − R_g (p_a − p_b)‖², one rotation per group. Elements:
/// a group per element holding its edges; spokes: a group per vertex i holding (i, j, w_ij).
struct DenseArap {
  Eigen::MatrixXd rest;  // #V × 3
  std::vector<std::vector<WeightedEdge>> groups;
  int dimension = 3;  // 2: rotations about z fitted to the xy block
};

/// ½ cot of the angle at corner k of each triangle, from the angle itself.
/// Spokes: a group per vertex i holding (i, j, weight(w_ij)) for each neighbour j, with w_ij the
/// sum of the `contributions` (a, b, c) to edge {a, b} (each element's share) and `weight` what
/// the weight type makes of that sum (clamping after the sum, or uniform).
template <class Weight>
inline void addSpokeGroups(DenseArap& d, Eigen::Index n,
                           const std::vector<WeightedEdge>& contributions, Weight weight) {
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXi adjacent = Eigen::MatrixXi::Zero(n, n);
  for (const WeightedEdge& e : contributions) {
    w(e.a, e.b) += e.w, w(e.b, e.a) += e.w;
    adjacent(e.a, e.b) = adjacent(e.b, e.a) = 1;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    std::vector<WeightedEdge> g;
    for (Eigen::Index j = 0; j < n; ++j)
      if (adjacent(i, j))
        g.push_back(
            {static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j), weight(w(i, j))});
    d.groups.push_back(std::move(g));
  }
}

inline std::vector<double> halfCotAngles(const arap::Positions& p, const arap::Triangles& t) {
  std::vector<double> out;
  for (Eigen::Index f = 0; f < t.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = p.row(t(f, k));
      const Eigen::Vector3d u = Eigen::Vector3d(p.row(t(f, (k + 1) % 3))) - a;
      const Eigen::Vector3d v = Eigen::Vector3d(p.row(t(f, (k + 2) % 3))) - a;
      const double angle = std::acos(u.normalized().dot(v.normalized()));
      out.push_back(0.5 / std::tan(angle));
    }
  return out;
}

/// The six corner pairs of a tetrahedron, in the order the tests list weights.
inline constexpr std::array<std::array<int, 2>, 6> kPairs = {
    {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}};

/// c_ij = (1/6) l_kl cot θ_kl for each pair ij (kPairs order), with kl the opposite edge and θ_kl
/// the tetrahedron's dihedral angle there, measured between the two faces through kl.
inline std::vector<double> dihedralWeights(const arap::Positions& p, const arap::Tetrahedra& t) {
  std::vector<double> out;
  for (Eigen::Index e = 0; e < t.rows(); ++e)
    for (const auto& [i, j] : kPairs) {
      int other[2], n = 0;
      for (int c = 0; c < 4; ++c)
        if (c != i && c != j) other[n++] = c;
      const Eigen::Vector3d pk = p.row(t(e, other[0])), pl = p.row(t(e, other[1]));
      const Eigen::Vector3d axis = (pl - pk).normalized();
      // The faces (k, l, i) and (k, l, j): their directions away from the edge, in the plane
      // perpendicular to it.
      Eigen::Vector3d di = Eigen::Vector3d(p.row(t(e, i))) - pk;
      Eigen::Vector3d dj = Eigen::Vector3d(p.row(t(e, j))) - pk;
      di -= di.dot(axis) * axis;
      dj -= dj.dot(axis) * axis;
      const double theta = std::acos(di.normalized().dot(dj.normalized()));
      out.push_back((pl - pk).norm() / (6.0 * std::tan(theta)));
    }
  return out;
}

inline Eigen::Matrix3d fitRotation(const Eigen::Matrix3d& s, int dimension) {
  if (dimension == 2) {
    const Eigen::Matrix2d block = s.topLeftCorner<2, 2>();
    Eigen::JacobiSVD<Eigen::Matrix2d> svd(block, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix2d d = Eigen::Matrix2d::Identity();
    d(1, 1) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    r.topLeftCorner<2, 2>() = svd.matrixV() * d * svd.matrixU().transpose();
    return r;
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixV() * d * svd.matrixU().transpose();  // maximises tr(R S)
}

inline std::vector<Eigen::Matrix3d> fitAll(const DenseArap& m, const Eigen::MatrixXd& x) {
  std::vector<Eigen::Matrix3d> r;
  for (const auto& g : m.groups) {
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    for (const auto& e : g)
      s += e.w * (m.rest.row(e.a) - m.rest.row(e.b)).transpose() * (x.row(e.a) - x.row(e.b));
    r.push_back(fitRotation(s, m.dimension));
  }
  return r;
}

inline double energy(const DenseArap& m, const Eigen::MatrixXd& x) {
  const auto r = fitAll(m, x);
  double e = 0;
  for (std::size_t g = 0; g < m.groups.size(); ++g)
    for (const auto& edge : m.groups[g]) {
      const Eigen::Vector3d d = (x.row(edge.a) - x.row(edge.b)).transpose();
      const Eigen::Vector3d p = (m.rest.row(edge.a) - m.rest.row(edge.b)).transpose();
      e += edge.w * (d - r[g] * p).squaredNorm();
    }
  return e;
}

/// One plain iteration: fit rotations to x, then minimise over the free vertices with the
/// constrained ones (mask) held where x has them.
inline Eigen::MatrixXd iterate(const DenseArap& m, const std::vector<std::uint8_t>& constrained,
                               const Eigen::MatrixXd& x) {
  const auto n = m.rest.rows();
  const auto r = fitAll(m, x);
  Eigen::MatrixXd lap = Eigen::MatrixXd::Zero(n, n), b = Eigen::MatrixXd::Zero(n, 3);
  for (std::size_t g = 0; g < m.groups.size(); ++g)
    for (const auto& e : m.groups[g]) {
      lap(e.a, e.a) += e.w, lap(e.b, e.b) += e.w, lap(e.a, e.b) -= e.w, lap(e.b, e.a) -= e.w;
      const Eigen::Vector3d rotated = r[g] * (m.rest.row(e.a) - m.rest.row(e.b)).transpose();
      b.row(e.a) += e.w * rotated.transpose();
      b.row(e.b) -= e.w * rotated.transpose();
    }
  std::vector<Eigen::Index> freeIds;
  for (Eigen::Index v = 0; v < n; ++v)
    if (!constrained[v]) freeIds.push_back(v);
  const auto f = static_cast<Eigen::Index>(freeIds.size());
  Eigen::MatrixXd lff(f, f), rhs(f, 3);
  for (Eigen::Index i = 0; i < f; ++i) {
    rhs.row(i) = b.row(freeIds[i]);
    for (Eigen::Index v = 0; v < n; ++v)
      if (constrained[v]) rhs.row(i) -= lap(freeIds[i], v) * x.row(v);
    for (Eigen::Index j = 0; j < f; ++j) lff(i, j) = lap(freeIds[i], freeIds[j]);
  }
  const Eigen::MatrixXd solved = lff.ldlt().solve(rhs);
  Eigen::MatrixXd out = x;
  for (Eigen::Index i = 0; i < f; ++i) out.row(freeIds[i]) = solved.row(i);
  return out;
}

/// The rest pose with the targets pasted in (libigl's convention: rotations are fitted first).
inline Eigen::MatrixXd start(const arap::Mesh& mesh, const arap::Constraints& c) {
  arap::Positions x = mesh.positions;
  c.applyTargets(mesh.positions, x);
  return x;
}

/// Largest distance between two poses' vertices.
inline double maxDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).rowwise().norm().maxCoeff();
}

}  // namespace test

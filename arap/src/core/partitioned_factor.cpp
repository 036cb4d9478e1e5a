#include "cholmod_support.hpp"

#ifdef ARAP_HAVE_CHOLMOD

#include <algorithm>
#include <cassert>

#include <Eigen/Dense>

#include "parallel.hpp"
#include "thread_settings.hpp"

namespace arap::detail {

namespace {

// L_ff in nested dissection order, from a tree whose leaves share no edge and whose internal
// node h carries a separator S_h that cuts its two subtrees apart. For two leaves:
//
//   K = | K_00   0    K_0S |        L = | L_00   0     0  |
//       |  0    K_11  K_1S |            |  0    L_11   0  |
//       | K_S0  K_S1  K_SS |            | L_S0  L_S1  L_S |
//
// and in general, the multifrontal method (Duff & Reid 1983; Liu 1992, "The multifrontal method
// for sparse matrix solution"). Each leaf l is factored on a pool thread as the principal
// submatrix M_l of K on l ∪ B_l, where B_l are the vertices of the leaf's ancestors' separators
// that it touches, last: CHOLMOD's factor of M_l holds L_ll, L_Bl and a last block L'_l with
// L'_l L'_lᵀ = K_BB − L_Bl L_Blᵀ, so the leaf's update to the separators is
// C_l = −L_Bl L_Blᵀ = L'_l L'_lᵀ − K_BB. Node h's dense frontal matrix spans S_h and the
// separators of all its ancestors, A_h; it sums K's entries in S_h's columns and its children's
// updates, and a partial Cholesky gives L_S (S_h's diagonal block), L_AS = F_AS L_S⁻ᵀ and the
// update F_AA − L_AS L_ASᵀ for its parent. Nodes of one depth are factored on the pool, the
// deepest first. The separators are small beside the leaves (544 of 111k unknowns on igea in
// halves). A solve runs the leaves' forward substitutions on the pool, the separators' dense
// forward solves up the tree and back down, then the leaves' back substitutions on the pool,
// over the CHOLMOD factors as they are (their B rows index the separators).
class PartitionedSystem final : public System {
 public:
  explicit PartitionedSystem(std::size_t partitions) : leaves_(partitions), nodes_(partitions) {
    for (Leaf& leaf : leaves_) startQuiet(leaf.common);
  }
  ~PartitionedSystem() override {
    for (Leaf& leaf : leaves_) {
      cholmod_free_factor(&leaf.factor, &leaf.common);
      cholmod_finish(&leaf.common);
    }
  }
  PartitionedSystem(const PartitionedSystem&) = delete;
  PartitionedSystem& operator=(const PartitionedSystem&) = delete;

  /// `supernodalFrom`: the leaf size from which Auto factors a leaf supernodally. False where
  /// the cut does not serve (a leaf's separator did not stay last).
  Result<bool> factor(const LowerColumns& a, const FreeParts& parts, SolverKind kind,
                      std::size_t supernodalFrom) {
    const std::size_t count = parts.count();
    // Separators in one array, deeper nodes first (heap P − 1 down to 1), each node's rows
    // contiguous: index g of a separator vertex.
    std::vector<std::int32_t> separatorOf(a.n, -1);
    for (std::size_t h = count; h-- > 1;) {
      Node& node = nodes_[h];
      node.first = separator_.size();
      node.size = parts.separators[h].size();
      for (const std::int32_t k : parts.separators[h]) {
        separatorOf[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(separator_.size());
        separator_.push_back(k);
      }
    }
    // A node's front: its own separator, then its parent's, its grandparent's... so that a
    // child's update spans exactly its parent's front, in the same order.
    for (std::size_t h = 1; h < count; ++h) {
      Node& node = nodes_[h];
      for (std::size_t up = h; up >= 1; up /= 2)
        for (std::size_t q = 0; q < nodes_[up].size; ++q)
          node.front.push_back(static_cast<std::int32_t>(nodes_[up].first + q));
    }
    std::vector<Result<bool>> done(count, false);
    detail::ThreadPool::shared().forChunks(
        static_cast<std::int64_t>(count), 1, [&](std::int64_t l, std::int64_t, unsigned) {
          const detail::CholmodThreadScope threads;  // a worker's own OpenMP setting
          done[static_cast<std::size_t>(l)] =
              factorLeaf(a, parts, separatorOf, static_cast<std::size_t>(l), kind, supernodalFrom);
        });
    for (const auto& r : done)
      if (!r) return r.error();
    for (const auto& r : done)
      if (!*r) return false;

    // The nodes, a depth at a time from the deepest: heap nodes [2^d, 2^(d+1)).
    for (std::size_t depthStart = count / 2; depthStart >= 1; depthStart /= 2) {
      std::vector<Result<void>> nodeDone(depthStart);
      detail::ThreadPool::shared().forChunks(
          static_cast<std::int64_t>(depthStart), 1, [&](std::int64_t i, std::int64_t, unsigned) {
            nodeDone[static_cast<std::size_t>(i)] =
                factorNode(a, separatorOf, depthStart + static_cast<std::size_t>(i));
          });
      for (const auto& r : nodeDone)
        if (!r) return r.error();
    }
    bool supernodal = false;
    for (const Leaf& leaf : leaves_) {
      factorNonZeros_ += leaf.ownNonZeros;
      supernodal = supernodal || leaf.supernodal;
    }
    for (std::size_t h = 1; h < count; ++h) {
      const Node& node = nodes_[h];
      factorNonZeros_ +=
          node.size * (node.size + 1) / 2 + node.size * (node.front.size() - node.size);
    }
    solverName_ = std::string(supernodal ? "cholmod-supernodal" : "cholmod-simplicial") +
                  (count == 2 ? "-halves" : "-partitioned-" + std::to_string(count));
    partitions_ = count;
    separatorWork_.resize(static_cast<Eigen::Index>(separator_.size()), 3);
    return true;
  }

  void solve(const FreeVectors& b, FreeVectors& x) const override {
    assert(static_cast<std::size_t>(b.rows()) == freeCount());
    x.resize(b.rows(), 3);
    auto& pool = detail::ThreadPool::shared();
    const auto count = static_cast<std::int64_t>(leaves_.size());
    pool.forChunks(count, 1, [&](std::int64_t l, std::int64_t, unsigned) {
      forward(leaves_[static_cast<std::size_t>(l)], b);
    });
    // The separators' right-hand side less every leaf's L_Bl y_l (the leaves' B rows hold it),
    // summed in leaf order so that every solve gives the same bits.
    Eigen::MatrixXd& z = separatorWork_;
    for (std::size_t g = 0; g < separator_.size(); ++g)
      for (int d = 0; d < 3; ++d) z(static_cast<Eigen::Index>(g), d) = b(separator_[g], d);
    for (const Leaf& leaf : leaves_)
      for (std::size_t q = 0; q < leaf.boundary.size(); ++q)
        for (int d = 0; d < 3; ++d) z(leaf.boundary[q], d) += leaf.work[3 * (leaf.n + q) + d];
    // Forward up the tree (deepest first: heap P − 1 down to 1), then back down.
    for (std::size_t h = leaves_.size(); h-- > 1;) {
      const Node& node = nodes_[h];
      if (node.size == 0) continue;
      auto own =
          z.middleRows(static_cast<Eigen::Index>(node.first), static_cast<Eigen::Index>(node.size));
      node.diagonal.matrixL().solveInPlace(own);
      if (node.below.rows() == 0) continue;
      node.work.noalias() = node.below * own;
      for (Eigen::Index r = 0; r < node.work.rows(); ++r)
        z.row(node.front[node.size + static_cast<std::size_t>(r)]) -= node.work.row(r);
    }
    for (std::size_t h = 1; h < leaves_.size(); ++h) {
      const Node& node = nodes_[h];
      if (node.size == 0) continue;
      auto own =
          z.middleRows(static_cast<Eigen::Index>(node.first), static_cast<Eigen::Index>(node.size));
      if (node.below.rows() > 0) {
        for (Eigen::Index r = 0; r < node.work.rows(); ++r)
          node.work.row(r) = z.row(node.front[node.size + static_cast<std::size_t>(r)]);
        own.noalias() -= node.below.transpose() * node.work;
      }
      node.diagonal.matrixU().solveInPlace(own);
    }
    for (std::size_t g = 0; g < separator_.size(); ++g)
      x.row(separator_[g]) = z.row(static_cast<Eigen::Index>(g));
    pool.forChunks(count, 1, [&](std::int64_t l, std::int64_t, unsigned) {
      backward(leaves_[static_cast<std::size_t>(l)], x);
    });
  }

  SparsityImage factorImage() const override {
    // The leaves' columns in turn, then the separators' dense blocks in separator order.
    std::size_t first = 0;
    for (const Leaf& leaf : leaves_) first += leaf.n;
    PatternBinner bin(freeCount());
    std::size_t offset = 0;
    for (const Leaf& leaf : leaves_) {
      const auto [p, rows, nz, values] = FactorColumns(*leaf.factor);
      for (std::size_t col = 0; col < leaf.n; ++col)
        for (int e = p[col]; e < p[col] + nz[col]; ++e) {
          const auto r = static_cast<std::size_t>(rows[e]);
          bin.add(
              r < leaf.n ? offset + r : first + static_cast<std::size_t>(leaf.boundary[r - leaf.n]),
              offset + col);
        }
      offset += leaf.n;
    }
    for (std::size_t h = 1; h < leaves_.size(); ++h) {
      const Node& node = nodes_[h];
      for (std::size_t col = 0; col < node.size; ++col)
        for (std::size_t r = col; r < node.front.size(); ++r)
          bin.add(first + static_cast<std::size_t>(node.front[r]), first + node.first + col);
    }
    return bin.take();
  }

 private:
  struct Leaf {
    cholmod_common common{};
    cholmod_factor* factor = nullptr;  // of M_l: the leaf's n columns, then B_l's
    std::size_t n = 0;
    std::vector<std::int32_t> freeIndex;  // n: free index of factor column j
    std::vector<std::int32_t> boundary;   // |B_l|: separator index g of factor column n + q
    std::size_t ownNonZeros = 0;          // in the leaf's n columns
    bool supernodal = false;              // how it was factored
    Eigen::MatrixXd update;               // C_l (lower), over `boundary`, while factoring
    mutable std::vector<double> work;     // (n + |B_l|) × 3, one row per factor column
  };
  // Heap node h of the tree: its separator, rows [first, first + size) of the separators, and
  // its block of the factor, dense.
  struct Node {
    std::size_t first = 0, size = 0;
    std::vector<std::int32_t> front;       // separator indices: its own, then its ancestors'
    Eigen::LLT<Eigen::MatrixXd> diagonal;  // L_S
    Eigen::MatrixXd below;                 // L_AS: (front − size) × size
    Eigen::MatrixXd update;                // F_AA − L_AS L_ASᵀ (lower), while factoring
    mutable Eigen::MatrixXd work;          // (front − size) × 3
  };

  // False where the separator does not stay last in the leaf's factor.
  Result<bool> factorLeaf(const LowerColumns& a, const FreeParts& parts,
                          const std::vector<std::int32_t>& separatorOf, std::size_t l,
                          SolverKind kind, std::size_t supernodalFrom) {
    Leaf& leaf = leaves_[l];
    const auto& own = parts.leaves[l];
    leaf.n = own.size();
    // B_l: the separator vertices that share an entry of L_ff with the leaf.
    std::vector<std::uint8_t> inLeaf(a.n, 0);
    for (const std::int32_t k : own) inLeaf[static_cast<std::size_t>(k)] = 1;
    std::vector<std::uint8_t> touched(separator_.size(), 0);
    for (std::size_t c = 0; c < a.n; ++c)
      for (auto e = a.start[c] + 1; e < a.start[c + 1]; ++e) {
        const auto r = static_cast<std::size_t>(a.rows[e]);
        if (inLeaf[c] && separatorOf[r] >= 0) touched[static_cast<std::size_t>(separatorOf[r])] = 1;
        if (inLeaf[r] && separatorOf[c] >= 0) touched[static_cast<std::size_t>(separatorOf[c])] = 1;
      }
    std::vector<std::int32_t> boundary;  // separator indices, ascending
    for (std::size_t g = 0; g < touched.size(); ++g)
      if (touched[g]) boundary.push_back(static_cast<std::int32_t>(g));
    const std::size_t s = boundary.size();
    std::vector<std::int32_t> selected(own);
    for (const std::int32_t g : boundary)
      selected.push_back(separator_[static_cast<std::size_t>(g)]);
    std::vector<std::int32_t> position(a.n, -1);
    const LowerColumns m = principal(a, selected, position);
    std::vector<std::int32_t> order(selected.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<std::int32_t>(k);
    const bool supernodal =
        kind == SolverKind::Cholmod || (kind == SolverKind::Auto && leaf.n >= supernodalFrom);
    leaf.supernodal = supernodal;
    // CHOLMOD postorders the elimination tree; B_l, an ancestor of every column that reaches
    // it, stays last unless part of the leaf does not reach it at all. Refuse that from the
    // analysis, before any numeric work (the caller then tries fewer partitions, down to L_ff
    // whole). A component of the mesh inside a leaf, away from the separators, has not caused
    // it (tests/arap/partition_test.cpp).
    const std::size_t n = leaf.n;
    auto boundaryLast = [&](const int* perm) {
      for (std::size_t j = 0; j < n + s; ++j)
        if ((j < n) != (static_cast<std::size_t>(perm[j]) < n)) return false;
      return true;
    };
    auto factor = factorLower(m, order, supernodal, leaf.common, boundaryLast);
    if (!factor) return factor.error();
    if (!*factor) return false;
    leaf.factor = *factor;
    const auto* perm = static_cast<const int*>(leaf.factor->Perm);
    leaf.freeIndex.resize(leaf.n);
    leaf.boundary.resize(s);
    for (std::size_t j = 0; j < leaf.n + s; ++j) {
      const auto local = static_cast<std::size_t>(perm[j]);
      if (j < leaf.n)
        leaf.freeIndex[j] = selected[local];
      else
        leaf.boundary[j - leaf.n] = boundary[local - leaf.n];
    }
    // L'_l in factor columns, then C_l = L'_l L'_lᵀ − K_BB (K_BB: M_l's last block, whose
    // rows and columns are B_l in `boundary` order).
    const auto [p, rows, nz, values] = FactorColumns(*leaf.factor);
    const auto size = static_cast<Eigen::Index>(s);
    Eigen::MatrixXd last = Eigen::MatrixXd::Zero(size, size);
    for (std::size_t q = 0; q < s; ++q) {
      const std::size_t col = leaf.n + q;
      for (int e = p[col]; e < p[col] + nz[col]; ++e)
        last(static_cast<Eigen::Index>(static_cast<std::size_t>(rows[e]) - leaf.n),
             static_cast<Eigen::Index>(q)) = values[e];
    }
    leaf.update = Eigen::MatrixXd::Zero(size, size);
    leaf.update.selfadjointView<Eigen::Lower>().rankUpdate(last);
    // Factor column n + q is B_l's entry perm[n + q] − n of M_l.
    std::vector<std::int32_t> columnOf(s);
    for (std::size_t q = 0; q < s; ++q)
      columnOf[static_cast<std::size_t>(perm[leaf.n + q]) - leaf.n] = static_cast<std::int32_t>(q);
    for (std::size_t c = leaf.n; c < m.n; ++c)
      for (auto e = m.start[c]; e < m.start[c + 1]; ++e) {
        const auto r = static_cast<std::size_t>(m.rows[e]);
        if (r < leaf.n) continue;
        const std::int32_t qr = columnOf[r - leaf.n], qc = columnOf[c - leaf.n];
        leaf.update(std::max(qr, qc), std::min(qr, qc)) -= m.values[static_cast<std::size_t>(e)];
      }
    // The conversion from supernodal form keeps the zeros that relaxed supernodes store (a
    // fifth of the half's columns on igea): drop them from the leaf's columns, which leaves
    // the factor unpacked (a column's entries start at p[j] and number nz[j]) and every solve
    // with less to read. The diagonal, first in each column, is not zero.
    for (std::size_t col = 0; col < leaf.n; ++col) {
      int kept = p[col];
      for (int e = p[col]; e < p[col] + nz[col]; ++e)
        if (values[e] != 0.0) {
          rows[kept] = rows[e];
          values[kept++] = values[e];
        }
      nz[col] = kept - p[col];
      leaf.ownNonZeros += static_cast<std::size_t>(nz[col]);
    }
    leaf.work.assign(3 * (leaf.n + s), 0.0);
    return true;
  }

  // Node h's frontal matrix, its partial Cholesky, and its update for its parent.
  Result<void> factorNode(const LowerColumns& a, const std::vector<std::int32_t>& separatorOf,
                          std::size_t h) {
    Node& node = nodes_[h];
    const auto frontSize = static_cast<Eigen::Index>(node.front.size());
    std::vector<std::int32_t> at(separator_.size(), -1);  // separator index → front row
    for (std::size_t r = 0; r < node.front.size(); ++r)
      at[static_cast<std::size_t>(node.front[r])] = static_cast<std::int32_t>(r);
    Eigen::MatrixXd f = Eigen::MatrixXd::Zero(frontSize, frontSize);
    // K's entries with both ends in the front and one in S_h: the vertices of the front's
    // columns (lower storage puts an entry in the column of the smaller free index).
    const auto own = static_cast<std::int32_t>(node.size);
    for (const std::int32_t g : node.front) {
      const auto c = static_cast<std::size_t>(separator_[static_cast<std::size_t>(g)]);
      for (auto e = a.start[c]; e < a.start[c + 1]; ++e) {
        const std::int32_t gr = separatorOf[static_cast<std::size_t>(a.rows[e])];
        if (gr < 0) continue;
        const std::int32_t fr = at[static_cast<std::size_t>(gr)],
                           fc = at[static_cast<std::size_t>(g)];
        if (fr < 0 || (fr >= own && fc >= own)) continue;
        f(std::max(fr, fc), std::min(fr, fc)) += a.values[static_cast<std::size_t>(e)];
      }
    }
    // The children's updates: a leaf's over its boundary, a node's over this whole front.
    for (const std::size_t child : {2 * h, 2 * h + 1}) {
      if (child >= leaves_.size()) {
        Leaf& leaf = leaves_[child - leaves_.size()];
        for (std::size_t qc = 0; qc < leaf.boundary.size(); ++qc) {
          const std::int32_t fc = at[static_cast<std::size_t>(leaf.boundary[qc])];
          for (std::size_t qr = qc; qr < leaf.boundary.size(); ++qr) {
            const std::int32_t fr = at[static_cast<std::size_t>(leaf.boundary[qr])];
            f(std::max(fr, fc), std::min(fr, fc)) +=
                leaf.update(static_cast<Eigen::Index>(qr), static_cast<Eigen::Index>(qc));
          }
        }
        leaf.update = {};
      } else {
        Node& below = nodes_[child];
        f.triangularView<Eigen::Lower>() += below.update;
        below.update = {};
      }
    }
    const auto s = static_cast<Eigen::Index>(node.size);
    const Eigen::Index rest = frontSize - s;
    node.work.resize(rest, 3);
    node.update = f.bottomRightCorner(rest, rest);
    if (s == 0) return {};  // nothing to eliminate: the children's updates pass through
    node.diagonal.compute(f.topLeftCorner(s, s));
    if (node.diagonal.info() != Eigen::Success) return makeError(kNotPositiveDefinite);
    if (rest == 0) return {};  // the root
    node.below = f.bottomLeftCorner(rest, s);
    node.diagonal.matrixU().solveInPlace<Eigen::OnTheRight>(node.below);
    node.update.selfadjointView<Eigen::Lower>().rankUpdate(node.below, -1.0);
    return {};
  }

  // y_l = L_ll⁻¹ b_l, leaving −L_Bl y_l in the boundary's rows of the leaf's work.
  static void forward(const Leaf& leaf, const FreeVectors& b) {
    const auto [p, rows, nz, values] = FactorColumns(*leaf.factor);
    double* w = leaf.work.data();
    for (std::size_t j = 0; j < leaf.n; ++j)
      for (int d = 0; d < 3; ++d) w[3 * j + d] = b(leaf.freeIndex[j], d);
    std::fill(w + 3 * leaf.n, w + leaf.work.size(), 0.0);
    for (std::size_t j = 0; j < leaf.n; ++j) {
      const int begin = p[j], end = p[j] + nz[j];
      const double inverse = 1.0 / values[begin];  // the diagonal comes first
      const double y0 = w[3 * j] * inverse, y1 = w[3 * j + 1] * inverse,
                   y2 = w[3 * j + 2] * inverse;
      w[3 * j] = y0;
      w[3 * j + 1] = y1;
      w[3 * j + 2] = y2;
      for (int e = begin + 1; e < end; ++e) {
        double* row = w + 3 * static_cast<std::size_t>(rows[e]);
        const double l = values[e];
        row[0] -= l * y0;
        row[1] -= l * y1;
        row[2] -= l * y2;
      }
    }
  }

  // x_l = L_llᵀ⁻¹ (y_l − L_Blᵀ x_B), with x_B in the separators' work.
  void backward(const Leaf& leaf, FreeVectors& x) const {
    const auto [p, rows, nz, values] = FactorColumns(*leaf.factor);
    double* w = leaf.work.data();
    for (std::size_t q = 0; q < leaf.boundary.size(); ++q)
      for (int d = 0; d < 3; ++d) w[3 * (leaf.n + q) + d] = separatorWork_(leaf.boundary[q], d);
    for (std::size_t j = leaf.n; j-- > 0;) {
      const int begin = p[j], end = p[j] + nz[j];
      double x0 = w[3 * j], x1 = w[3 * j + 1], x2 = w[3 * j + 2];
      for (int e = begin + 1; e < end; ++e) {
        const double* row = w + 3 * static_cast<std::size_t>(rows[e]);
        const double l = values[e];
        x0 -= l * row[0];
        x1 -= l * row[1];
        x2 -= l * row[2];
      }
      const double inverse = 1.0 / values[begin];
      w[3 * j] = x0 * inverse;
      w[3 * j + 1] = x1 * inverse;
      w[3 * j + 2] = x2 * inverse;
      for (int d = 0; d < 3; ++d) x(leaf.freeIndex[j], d) = w[3 * j + d];
    }
  }

  std::vector<Leaf> leaves_;               // P
  std::vector<Node> nodes_;                // P, by heap index; [0] unused
  std::vector<std::int32_t> separator_;    // free indices of the separators, deeper nodes first
  mutable Eigen::MatrixXd separatorWork_;  // separators × 3: right-hand side, y, then x
};

}  // namespace

// The free indices of a partitioned factor with `count` leaves (a power of two, at most the
// ordering's), each list in elimination order, from a Halves ordering: its tree's nodes deeper
// than log2(count) merge into leaves. Refused where it does not split this free set usefully:
// where the largest leaf, which the others wait for, holds over 1.6 times its fair share (in
// halves: the smaller half keeps less than a fifth of the free vertices) or a leaf is empty,
// where a separator is larger than options.maxSeparator, or where all of them together hold
// over a sixteenth of the free vertices.
std::optional<FreeParts> freeParts(const Ordering& ordering, const std::vector<std::int32_t>& order,
                                   const std::vector<std::uint32_t>& freeVertices,
                                   std::size_t count, const SolverOptions& options) {
  const std::size_t tree = ordering.partitions;
  if (ordering.part.empty() || count < 2 || count > tree) return std::nullopt;
  int treeDepth = 0, depth = 0;
  while ((std::size_t{1} << treeDepth) < tree) ++treeDepth;
  while ((std::size_t{1} << depth) < count) ++depth;
  FreeParts parts;
  parts.leaves.resize(count);
  parts.separators.resize(count);
  for (const std::int32_t k : order) {
    const std::size_t id = ordering.part[freeVertices[static_cast<std::size_t>(k)]];
    // The heap node of `id`, and its depth.
    const std::size_t heap = id < tree ? tree + id : id - tree + 1;
    int level = 0;
    while ((heap >> (level + 1)) != 0) ++level;
    if (level >= depth)
      parts.leaves[(heap >> (level - depth)) - count].push_back(k);
    else
      parts.separators[heap].push_back(k);
  }
  const std::size_t nf = freeVertices.size();
  std::size_t separators = 0, smallest = nf, largest = 0;
  for (std::size_t h = 1; h < count; ++h) {
    if (parts.separators[h].size() > options.maxSeparator) return std::nullopt;
    separators += parts.separators[h].size();
  }
  for (const auto& leaf : parts.leaves) {
    smallest = std::min(smallest, leaf.size());
    largest = std::max(largest, leaf.size());
  }
  if (smallest == 0 || largest * count * 5 > nf * 8 || separators == 0 || separators * 16 > nf)
    return std::nullopt;
  return parts;
}

Result<std::unique_ptr<System>> factorPartitioned(const LowerColumns& lff, const FreeParts& parts,
                                                  SolverKind kind, std::size_t supernodalFrom) {
  auto system = std::make_unique<PartitionedSystem>(parts.count());
  auto served = system->factor(lff, parts, kind, supernodalFrom);
  if (!served) return served.error();
  if (!*served) return std::unique_ptr<System>();
  return std::unique_ptr<System>(std::move(system));
}

}  // namespace arap::detail

#endif

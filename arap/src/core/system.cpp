// The global step (Sorkine & Alexa 2007, eq. 9): L_ff p_f = b_f − L_fc x_c.
//
// CHOLMOD is called directly rather than through Eigen's wrapper, which allocates and copies
// the right-hand side and the solution on every solve: here L_ff is assembled straight into
// CHOLMOD's compressed-column form, the fill-reducing ordering comes from the mesh (computed
// once, see computeOrdering) and cholmod_solve2 reuses its workspaces, so a solve allocates
// nothing.
#include "arap/system.hpp"
#include "stopwatch.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>

#include "arap/trace.hpp"
#include "parallel.hpp"
#include "thread_settings.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#ifdef ARAP_HAVE_CHOLMOD
#include <cholmod.h>
#endif

namespace arap {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Free vertices below which Auto takes CHOLMOD's simplicial factorization (see build()).
constexpr std::size_t kSimplicialBelow = 40000;
// Free vertices from which a solve runs in two lanes (see CholmodSystem::solve).
constexpr std::size_t kSplitSolveFrom = 40000;

using detail::Clock;
using detail::msSince;

// Bins (row, col) entries of an n × n matrix on a grid for System::matrixPattern(), through a
// table of each index's cell (a factor has millions of entries: two divisions each showed).
class PatternBinner {
 public:
  explicit PatternBinner(std::size_t n) {
    const std::size_t size = std::max<std::size_t>(n, 1);
    image_.size = static_cast<int>(std::min<std::size_t>(128, size));
    image_.counts.assign(static_cast<std::size_t>(image_.size) * image_.size, 0);
    cell_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      cell_[i] = static_cast<std::uint32_t>(i * static_cast<std::size_t>(image_.size) / size);
  }
  void add(std::size_t row, std::size_t col) {
    ++image_.counts[cell_[row] * static_cast<std::size_t>(image_.size) + cell_[col]];
  }
  SparsityImage take() { return std::move(image_); }

 private:
  std::vector<std::uint32_t> cell_;
  SparsityImage image_;
};

// The lower triangle of a symmetric matrix in compressed columns (the layout CHOLMOD reads):
// column k holds rows ≥ k, sorted, starting with the diagonal.
struct LowerColumns {
  std::size_t n = 0;
  std::vector<std::int32_t> start{0};  // n + 1
  std::vector<std::int32_t> rows;
  std::vector<double> values;  // empty for a pattern
  bool sorted = true;          // false: rows within a column in any order

  SparsityImage pattern() const {
    PatternBinner bin(n);
    for (std::size_t col = 0; col < n; ++col)
      for (auto k = start[col]; k < start[col + 1]; ++k)
        bin.add(static_cast<std::size_t>(rows[k]), col);
    return bin.take();
  }
};

#ifdef ARAP_HAVE_CHOLMOD  // for the factorization in halves and its ordering
// The principal submatrix of `a` on `selected` (indices of `a`), renumbered in that order:
// entry (r, c) of `a` with both selected lands at (max, min) of their new positions. Rows come
// out unsorted. `position` is scratch of a.n entries, all −1, and is left so.
LowerColumns principal(const LowerColumns& a, std::span<const std::int32_t> selected,
                       std::vector<std::int32_t>& position) {
  for (std::size_t k = 0; k < selected.size(); ++k)
    position[static_cast<std::size_t>(selected[k])] = static_cast<std::int32_t>(k);
  LowerColumns out;
  out.n = selected.size();
  out.sorted = false;
  const bool withValues = !a.values.empty();
  auto forEachEntry = [&](auto&& visit) {
    for (std::size_t c = 0; c < a.n; ++c) {
      const std::int32_t pc = position[c];
      if (pc < 0) continue;
      for (auto e = a.start[c]; e < a.start[c + 1]; ++e)
        if (const std::int32_t pr = position[static_cast<std::size_t>(a.rows[e])]; pr >= 0)
          visit(std::min(pr, pc), std::max(pr, pc), e);
    }
  };
  out.start.assign(out.n + 1, 0);
  forEachEntry([&](std::int32_t col, std::int32_t, std::int32_t) { ++out.start[col + 1]; });
  for (std::size_t k = 0; k < out.n; ++k) out.start[k + 1] += out.start[k];
  out.rows.resize(static_cast<std::size_t>(out.start[out.n]));
  if (withValues) out.values.resize(out.rows.size());
  std::vector<std::int32_t> fill(out.start.begin(), out.start.end() - 1);
  forEachEntry([&](std::int32_t col, std::int32_t row, std::int32_t e) {
    const auto at = static_cast<std::size_t>(fill[static_cast<std::size_t>(col)]++);
    out.rows[at] = row;
    if (withValues) out.values[at] = a.values[static_cast<std::size_t>(e)];
  });
  for (const std::int32_t v : selected) position[static_cast<std::size_t>(v)] = -1;
  return out;
}
#endif

std::string describeComponent(const Topology& t, std::uint32_t component) {
  std::size_t count = 0;
  std::uint32_t example = 0;
  for (std::uint32_t v = 0; v < t.component.size(); ++v)
    if (t.component[v] == component) {
      if (count == 0) example = v;
      ++count;
    }
  return "connected component " + std::to_string(component) + " (" + std::to_string(count) +
         " vertices, including vertex " + std::to_string(example) + ")";
}

const char* kNotPositiveDefinite =
    "the system matrix L_ff is not positive definite; negative cotangent weights can cause "
    "this: try cotan_clamped";

#ifdef ARAP_HAVE_CHOLMOD

// A CHOLMOD view of our arrays (no copy).
cholmod_sparse viewOf(const LowerColumns& a, bool patternOnly) {
  cholmod_sparse s{};
  s.nrow = s.ncol = a.n;
  s.nzmax = a.rows.size();
  s.p = const_cast<std::int32_t*>(a.start.data());
  s.i = const_cast<std::int32_t*>(a.rows.data());
  patternOnly = patternOnly || a.values.empty();
  s.x = patternOnly ? nullptr : const_cast<double*>(a.values.data());
  s.stype = -1;  // symmetric, lower triangle stored
  s.itype = CHOLMOD_INT;
  s.xtype = patternOnly ? CHOLMOD_PATTERN : CHOLMOD_REAL;
  s.dtype = CHOLMOD_DOUBLE;
  s.sorted = a.sorted ? 1 : 0;
  s.packed = 1;
  return s;
}

void startQuiet(cholmod_common& c) {
  cholmod_start(&c);
  c.print = 0;  // failures are reported through our own messages
  c.error_handler = nullptr;
}

SparsityImage patternOf(const cholmod_factor& f) {
  PatternBinner bin(f.n);
  if (f.is_super) {
    const auto* super = static_cast<const int*>(f.super);
    const auto* pi = static_cast<const int*>(f.pi);
    const auto* rows = static_cast<const int*>(f.s);
    for (std::size_t k = 0; k < f.nsuper; ++k)
      for (int col = super[k]; col < super[k + 1]; ++col)
        for (int r = pi[k]; r < pi[k + 1]; ++r)
          if (rows[r] >= col) bin.add(static_cast<std::size_t>(rows[r]), col);
  } else {
    const auto* p = static_cast<const int*>(f.p);
    const auto* rows = static_cast<const int*>(f.i);
    const auto* nz = static_cast<const int*>(f.nz);
    for (std::size_t col = 0; col < f.n; ++col)
      for (int r = p[col]; r < p[col] + nz[col]; ++r)
        bin.add(static_cast<std::size_t>(rows[r]), col);
  }
  return bin.take();
}

// Analyses and factors `a` in `order` (free positions in elimination order; empty: AMD) into
// an LLᵀ factor in simplicial, packed, monotonic form, even after a supernodal factorization:
// supernodal factors solve through BLAS calls on each supernode, which for three right-hand
// sides cost more than they save (measured on igea, 134k vertices: the simplicial solve of the
// same factor is about twice as fast), so the supernodal factorization's speed is kept and the
// factor converted once (an O(nnz) copy).
Result<cholmod_factor*> factorLower(const LowerColumns& a, std::vector<std::int32_t>& order,
                                    bool supernodal, cholmod_common& common) {
  common.supernodal = supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
  common.final_asis = 0;
  common.final_super = 0;
  common.final_ll = 1;
  common.final_pack = 1;
  common.final_monotonic = 1;
  common.nmethods = 1;
  common.method[0].ordering = order.empty() ? CHOLMOD_AMD : CHOLMOD_GIVEN;
  common.postorder = 1;
  cholmod_sparse view = viewOf(a, false);
  cholmod_factor* factor =
      cholmod_analyze_p(&view, order.empty() ? nullptr : order.data(), nullptr, 0, &common);
  if (!factor) return makeError("CHOLMOD could not analyse L_ff (out of memory?)");
  const int ok = cholmod_factorize(&view, factor, &common);
  if (!ok || common.status == CHOLMOD_NOT_POSDEF || factor->minor < factor->n || factor->is_super) {
    const bool notPositive = common.status == CHOLMOD_NOT_POSDEF || factor->minor < factor->n;
    cholmod_free_factor(&factor, &common);
    if (notPositive || !ok) return makeError(kNotPositiveDefinite);
    return makeError("CHOLMOD could not convert the factor (out of memory?)");
  }
  return factor;
}

class CholmodSystem final : public System {
 public:
  CholmodSystem() {
    for (Lane& lane : lanes_) startQuiet(lane.common);
  }
  ~CholmodSystem() override {
    for (Lane& lane : lanes_) {
      cholmod_free_dense(&lane.x, &lane.common);
      cholmod_free_dense(&lane.y, &lane.common);
      cholmod_free_dense(&lane.e, &lane.common);
    }
    cholmod_free_factor(&factor_, &common_);
    for (Lane& lane : lanes_) cholmod_finish(&lane.common);
  }
  CholmodSystem(const CholmodSystem&) = delete;
  CholmodSystem& operator=(const CholmodSystem&) = delete;

  /// `order`: free indices in elimination order, or empty to let CHOLMOD order (AMD).
  Result<void> factor(const LowerColumns& a, std::vector<std::int32_t> order, bool supernodal) {
    auto factor = factorLower(a, order, supernodal, common_);
    if (!factor) return factor.error();
    factor_ = *factor;
    factorNonZeros_ = static_cast<std::size_t>(common_.lnz);
    return {};
  }

  void solve(const FreeVectors& b, FreeVectors& x) const override {
    assert(static_cast<std::size_t>(b.rows()) == freeCount());
    x.resize(b.rows(), 3);
    // A triangular solve is bound by the latency of walking the factor more than by reading
    // it: on igea (111k unknowns, 5.8M non-zeros, 2 cores) one column takes 24.5 ms and all
    // three 34 ms. Two lanes, x and y in one and z in the other, run by the caller and the
    // pool's worker (the caller takes both when the worker is busy), take 28 ms there; on
    // indorelax (11k unknowns) the hand-over costs more than it saves (1.45 → 1.6–2.0 ms).
    if (freeCount() >= kSplitSolveFrom && detail::ThreadPool::shared().size() > 1) {
      detail::ThreadPool::shared().forChunks(2, 1, [&](std::int64_t lane, std::int64_t, unsigned) {
        solveColumns(lanes_[static_cast<std::size_t>(lane)], b, x, lane == 0 ? 0 : 2,
                     lane == 0 ? 2 : 1);
      });
    } else {
      solveColumns(lanes_[0], b, x, 0, 3);
    }
  }

  SparsityImage factorImage() const override { return patternOf(*factor_); }

 private:
  // One CHOLMOD common block and solve2's workspaces per lane of a solve: CHOLMOD keeps
  // status and workspace in its common block, so even a solve writes to it. The factor itself
  // is only read by a solve and is shared. The factorization uses lane 0's.
  struct Lane {
    cholmod_common common{};
    cholmod_dense *x = nullptr, *y = nullptr, *e = nullptr;
  };

  void solveColumns(Lane& lane, const FreeVectors& b, FreeVectors& x, std::size_t first,
                    std::size_t count) const {
    const std::size_t n = freeCount();
    cholmod_dense rhs{};
    rhs.nrow = rhs.d = n;
    rhs.ncol = count;
    rhs.nzmax = count * n;
    rhs.x = const_cast<double*>(b.data() + first * n);  // column-major: columns are contiguous
    rhs.xtype = CHOLMOD_REAL;
    rhs.dtype = CHOLMOD_DOUBLE;
    cholmod_solve2(CHOLMOD_A, factor_, &rhs, nullptr, &lane.x, nullptr, &lane.y, &lane.e,
                   &lane.common);
    std::memcpy(x.data() + first * n, lane.x->x, sizeof(double) * count * n);
  }

  mutable std::array<Lane, 2> lanes_;
  cholmod_common& common_ = lanes_[0].common;
  cholmod_factor* factor_ = nullptr;
};

// A simplicial CHOLMOD factor's columns: column j holds nz[j] entries from p[j], the diagonal
// first, each a row index and a value.
struct FactorColumns {
  int* p;
  int* rows;
  int* nz;
  double* values;
  explicit FactorColumns(const cholmod_factor& f)
      : p(static_cast<int*>(f.p)),
        rows(static_cast<int*>(f.i)),
        nz(static_cast<int*>(f.nz)),
        values(static_cast<double*>(f.x)) {}
};

// The free indices of a partitioned factor, each list in elimination order: leaf i of the tree
// (P leaves) in leaves[i], the separator of heap node h (1 ≤ h < P) in separators[h].
struct FreeParts {
  std::vector<std::vector<std::int32_t>> leaves;      // P
  std::vector<std::vector<std::int32_t>> separators;  // P; [0] unused
  std::size_t count() const { return leaves.size(); }
};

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

  /// `supernodalFrom`: the leaf size from which Auto factors a leaf supernodally.
  Result<void> factor(const LowerColumns& a, const FreeParts& parts, SolverKind kind,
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
    std::vector<Result<void>> done(count);
    detail::ThreadPool::shared().forChunks(
        static_cast<std::int64_t>(count), 1, [&](std::int64_t l, std::int64_t, unsigned) {
          const detail::CholmodThreadScope threads;  // a worker's own OpenMP setting
          done[static_cast<std::size_t>(l)] =
              factorLeaf(a, parts, separatorOf, static_cast<std::size_t>(l), kind, supernodalFrom);
        });
    for (const auto& r : done)
      if (!r) return r.error();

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
    return {};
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

  Result<void> factorLeaf(const LowerColumns& a, const FreeParts& parts,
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
    auto factor = factorLower(m, order, supernodal, leaf.common);
    if (!factor) return factor.error();
    leaf.factor = *factor;

    // CHOLMOD postorders the elimination tree; B_l, an ancestor of every column that reaches
    // it, stays last unless part of the leaf does not reach it at all. Refuse that (the caller
    // then tries fewer partitions, down to L_ff whole). A component of the mesh inside a leaf,
    // away from the separators, has not caused it (tests/arap/partition_test.cpp).
    const auto* perm = static_cast<const int*>(leaf.factor->Perm);
    leaf.freeIndex.resize(leaf.n);
    leaf.boundary.resize(s);
    for (std::size_t j = 0; j < leaf.n + s; ++j) {
      const auto local = static_cast<std::size_t>(perm[j]);
      if ((j < leaf.n) != (local < leaf.n)) return makeError("the separator did not stay last");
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
    return {};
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

#else

void logFallbackOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::fprintf(stderr, "solver: CHOLMOD is not in this build; using Eigen's SimplicialLDLT\n");
  });
}

#endif

class EigenSystem final : public System {
 public:
  Result<void> factor(const LowerColumns& a) {
    const auto n = static_cast<Eigen::Index>(a.n);
    const Eigen::Map<const SparseMatrix> lower(n, n, static_cast<Eigen::Index>(a.rows.size()),
                                               a.start.data(), a.rows.data(), a.values.data());
    solver_.compute(lower);
    // LDLᵀ succeeds on indefinite matrices: require a positive D, as Cholesky would.
    if (solver_.info() != Eigen::Success || (solver_.vectorD().array() <= 0).any())
      return makeError(kNotPositiveDefinite);
    factorNonZeros_ = static_cast<std::size_t>(SparseMatrix(solver_.matrixL()).nonZeros());
    return {};
  }
  void solve(const FreeVectors& b, FreeVectors& x) const override { x = solver_.solve(b); }
  SparsityImage factorImage() const override {
    const SparseMatrix l = solver_.matrixL();
    PatternBinner bin(static_cast<std::size_t>(l.rows()));
    for (Eigen::Index col = 0; col < l.outerSize(); ++col)
      for (SparseMatrix::InnerIterator it(l, col); it; ++it)
        bin.add(static_cast<std::size_t>(it.row()), static_cast<std::size_t>(it.col()));
    return bin.take();
  }

 private:
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> solver_;
};

#ifdef ARAP_HAVE_CHOLMOD  // the ordering and the cut are CHOLMOD's

// L's lower triangle over all vertices (pattern only matters), for ordering.
LowerColumns fullLaplacianPattern(const Topology& t) {
  LowerColumns a;
  a.n = t.vertexCount();
  a.rows.reserve(t.neighbors.size() / 2 + a.n);
  for (std::uint32_t i = 0; i < a.n; ++i) {
    a.rows.push_back(static_cast<std::int32_t>(i));
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e)
      if (t.neighbors[e] > i) a.rows.push_back(static_cast<std::int32_t>(t.neighbors[e]));
    a.start.push_back(static_cast<std::int32_t>(a.rows.size()));
  }
  a.values.assign(a.rows.size(), 1.0);
  return a;
}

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

// Cuts the mesh by planes, `levels` times: each region of the last cut (at first the whole
// mesh) through its median vertex across its bounding box's longest axis. A region's
// separator is the vertices of its lower side with a neighbour on its upper side, so no edge
// joins what is left of the two sides. Returns per vertex the part of the tree it is in (see
// Ordering::part; 2^levels leaves).
std::vector<std::uint8_t> cutRecursively(const ArapModel& model, int levels) {
  const Positions& p = model.rest.positions;
  const Topology& t = model.topology;
  const std::size_t n = t.vertexCount();
  const std::size_t count = std::size_t{1} << levels;
  // Per vertex, the heap node of its region, or of its separator where `fixed`.
  std::vector<std::uint32_t> node(n, 1);
  std::vector<std::uint8_t> fixed(n, 0);
  for (int level = 0; level < levels; ++level) {
    const std::uint32_t begin = 1u << level, end = 2u << level;
    std::vector<std::vector<std::uint32_t>> members(end - begin);
    for (std::uint32_t v = 0; v < n; ++v)
      if (!fixed[v]) members[node[v] - begin].push_back(v);
    for (std::uint32_t h = begin; h < end; ++h) {
      auto& region = members[h - begin];
      if (region.empty()) continue;
      Eigen::RowVector3d low = p.row(region[0]), high = low;
      for (const std::uint32_t v : region) {
        low = low.cwiseMin(p.row(v));
        high = high.cwiseMax(p.row(v));
      }
      Eigen::Index axis = 0;
      (high - low).maxCoeff(&axis);
      const auto middle = region.begin() + static_cast<std::ptrdiff_t>(region.size() / 2);
      std::nth_element(region.begin(), middle, region.end(),
                       [&](std::uint32_t a, std::uint32_t b) { return p(a, axis) < p(b, axis); });
      for (auto it = region.begin(); it != region.end(); ++it)
        node[*it] = it < middle ? 2 * h : 2 * h + 1;
    }
    for (std::uint32_t h = begin; h < end; ++h)
      for (const std::uint32_t v : members[h - begin]) {
        if (node[v] != 2 * h) continue;
        for (std::uint32_t e = t.offsets[v]; e < t.offsets[v + 1]; ++e) {
          const std::uint32_t u = t.neighbors[e];
          if (!fixed[u] && node[u] == 2 * h + 1) {
            node[v] = h;
            fixed[v] = 1;
            break;
          }
        }
      }
  }
  std::vector<std::uint8_t> part(n);
  for (std::uint32_t v = 0; v < n; ++v)
    part[v] = static_cast<std::uint8_t>(fixed[v] ? count + node[v] - 1 : node[v] - count);
  return part;
}

// AMD on each leaf of a cut (in parallel), then the separators, deeper nodes first: the order
// of a Halves ordering with `count` leaves. Empty when CHOLMOD fails.
std::vector<std::int32_t> orderPartitions(const LowerColumns& pattern,
                                          const std::vector<std::uint8_t>& part,
                                          std::size_t count) {
  std::vector<std::vector<std::int32_t>> members(2 * count - 1);
  for (std::uint32_t v = 0; v < part.size(); ++v)
    members[part[v]].push_back(static_cast<std::int32_t>(v));
  std::vector<std::uint8_t> ok(count, 0);
  detail::ThreadPool::shared().forChunks(
      static_cast<std::int64_t>(count), 1, [&](std::int64_t l, std::int64_t, unsigned) {
        const detail::CholmodThreadScope threads;
        auto& leaf = members[static_cast<std::size_t>(l)];
        std::vector<std::int32_t> position(pattern.n, -1);
        const LowerColumns sub = principal(pattern, leaf, position);
        cholmod_common common;
        startQuiet(common);
        cholmod_sparse view = viewOf(sub, true);
        std::vector<std::int32_t> local(sub.n);
        ok[static_cast<std::size_t>(l)] =
            sub.n == 0 || cholmod_amd(&view, nullptr, 0, local.data(), &common);
        cholmod_finish(&common);
        for (auto& k : local) k = leaf[static_cast<std::size_t>(k)];
        leaf = std::move(local);
      });
  if (std::find(ok.begin(), ok.end(), 0) != ok.end()) return {};
  std::vector<std::int32_t> order;
  order.reserve(part.size());
  for (std::size_t l = 0; l < count; ++l)
    order.insert(order.end(), members[l].begin(), members[l].end());
  // members[count + h − 1] is the separator of heap node h: h from count − 1 down to 1.
  for (std::size_t id = 2 * count - 1; id-- > count;)
    order.insert(order.end(), members[id].begin(), members[id].end());
  return order;
}

#endif  // ARAP_HAVE_CHOLMOD

}  // namespace

unsigned SolverOptions::partitions() const {
  const unsigned budget =
      threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  unsigned count = 1;
  while (count * 2 <= std::min(budget, kMaxPartitions)) count *= 2;
  return count;
}

std::shared_ptr<const Ordering> computeOrdering(const ArapModel& model, OrderingMethod method,
                                                const SolverOptions& options) {
  trace::Scope span("ordering", "solve");
  auto ordering = std::make_shared<Ordering>();
  ordering->method = "none";
#ifdef ARAP_HAVE_CHOLMOD
  const detail::CholmodThreadScope threads;
  const auto start = std::chrono::steady_clock::now();
  const LowerColumns a = fullLaplacianPattern(model.topology);
  if (a.n == 0) return ordering;
  cholmod_common common;
  startQuiet(common);
  cholmod_sparse view = viewOf(a, true);
  std::vector<std::int32_t> order(a.n);
  // Measured on the bend benchmark (2 cores, cotan_clamped, igea 134k vertices): METIS leaves
  // a quarter less fill than AMD (4.2M against 5.8M non-zeros) and solves a third faster, but
  // orders five times slower, which costs more than it saves on a cold start; Auto takes AMD
  // (on the partitions, from options.cutFrom vertices).
  bool done = false;
  // Measured on igea (`arap bench`, 2 cores, medians of 5): AMD on the two halves in parallel
  // (ordering 88–92 → 40–53 ms) and the halves factored on two threads (see
  // PartitionedSystem) took the cold factorization from 461–467 to 296–411 ms and a
  // refactorization from 301–312 to 226–284 ms, with 1 % more non-zeros in the factor; the cut
  // itself takes about 3 ms. SolverOptions::cutFrom (40k) is where the halves began to pay.
  const unsigned partitions = options.partitions();
  if (method == OrderingMethod::Halves ||
      (method == OrderingMethod::Auto && a.n >= options.cutFrom && partitions >= 2)) {
    const unsigned count = std::max(2u, partitions);
    int levels = 0;
    while ((1u << levels) < count) ++levels;
    auto part = cutRecursively(model, levels);
    if (auto nested = orderPartitions(a, part, count); !nested.empty()) {
      order = std::move(nested);
      ordering->part = std::move(part);
      ordering->partitions = count;
      ordering->method =
          count == 2 ? "halves+amd" : "partitioned-" + std::to_string(count) + "+amd";
      done = true;
    }
  }
  if (!done && cholmod_amd(&view, nullptr, 0, order.data(), &common)) {
    done = true;
    ordering->method = "amd";
  }
  cholmod_finish(&common);
  if (done) ordering->order = std::move(order);
  ordering->ms = msSince(start);
#else
  (void)model;
  (void)method;
  (void)options;
#endif
  return ordering;
}

const SparsityImage& System::factorPattern() const {
  std::call_once(factorPatternOnce_, [this] { factorPattern_ = factorImage(); });
  return factorPattern_;
}

double System::form(const FreeVectors& a, const FreeVectors& b) const {
  assert(static_cast<std::size_t>(a.rows()) == freeCount() && b.rows() == a.rows());
  // Column-major n × 3: coordinate c of row k is at [k + c n].
  const std::size_t n = freeCount();
  const double* pa = a.data();
  const double* pb = b.data();
  auto dot = [&](std::size_t i, std::size_t j) {
    return pa[i] * pb[j] + pa[i + n] * pb[j + n] + pa[i + 2 * n] * pb[j + 2 * n];
  };
  double sum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto begin = static_cast<std::size_t>(lowerStart_[k]);
    const auto end = static_cast<std::size_t>(lowerStart_[k + 1]);
    double column = lowerValues_[begin] * dot(k, k);  // the diagonal comes first
    for (std::size_t e = begin + 1; e < end; ++e) {
      const auto r = static_cast<std::size_t>(lowerRows_[e]);
      column += lowerValues_[e] * (dot(r, k) + dot(k, r));
    }
    sum += column;
  }
  return sum;
}

void System::constrainedTerm(const Positions& positions, FreeVectors& out) const {
  out.setZero(static_cast<Eigen::Index>(freeCount()), 3);
  // L_fc has −w_ij at (free i, constrained j).
  for (const Coupling& c : coupling_)
    for (int d = 0; d < 3; ++d) out(c.row, d) -= c.weight * positions(c.vertex, d);
}

void System::solve(const Positions& rhs, Positions& positions) const {
  FreeVectors lfc, b(static_cast<Eigen::Index>(freeCount()), 3), x;
  constrainedTerm(positions, lfc);
  for (std::size_t k = 0; k < freeCount(); ++k)
    for (int d = 0; d < 3; ++d) b(k, d) = rhs(freeVertices_[k], d) - lfc(k, d);
  solve(b, x);
  for (std::size_t k = 0; k < freeCount(); ++k) positions.row(freeVertices_[k]) = x.row(k);
}

Result<std::shared_ptr<const System>> System::build(const ArapModel& model,
                                                    std::span<const std::uint8_t> constrained,
                                                    SolverKind kind,
                                                    std::shared_ptr<const Ordering> ordering,
                                                    const SolverOptions& options) {
  trace::Scope span("factorize", "solve");
  const auto start = std::chrono::steady_clock::now();
  const Topology& t = model.topology;
  const std::size_t n = t.vertexCount();
  if (constrained.size() != n)
    return makeError("constrained mask has " + std::to_string(constrained.size()) +
                     " entries for a mesh of " + std::to_string(n) + " vertices");

  // A vertex with no edge (unreferenced by any face) has nothing to solve for: it stays put.
  std::vector<std::uint8_t> mask(constrained.begin(), constrained.end());
  for (std::uint32_t v = 0; v < n; ++v)
    if (t.degree(v) == 0) mask[v] = 1;

  std::vector<std::uint32_t> freeVertices;
  std::vector<std::int32_t> freeIndex(n, -1);
  for (std::uint32_t v = 0; v < n; ++v)
    if (!mask[v]) {
      freeIndex[v] = static_cast<std::int32_t>(freeVertices.size());
      freeVertices.push_back(v);
    }
  if (freeVertices.empty()) return makeError("no free vertex: every vertex is constrained");

  std::vector<std::uint8_t> anchored(t.componentCount, 0), hasFree(t.componentCount, 0);
  for (std::uint32_t v = 0; v < n; ++v) (mask[v] ? anchored : hasFree)[t.component[v]] = 1;
  for (std::uint32_t c = 0; c < t.componentCount; ++c)
    if (hasFree[c] && !anchored[c])
      return makeError(describeComponent(t, c) +
                       " has no fixed or handle vertex, so its position is undetermined");

  // L_ff's lower triangle, column by column (free vertices in vertex order, neighbours sorted,
  // so rows come out sorted), and the coupling to constrained vertices.
  const std::size_t nf = freeVertices.size();
  LowerColumns lff;
  lff.n = nf;
  lff.rows.reserve(t.neighbors.size() / 2 + nf);
  lff.values.reserve(lff.rows.capacity());
  std::vector<Coupling> coupling;
  for (std::size_t k = 0; k < nf; ++k) {
    const std::uint32_t i = freeVertices[k];
    const std::size_t diagonalAt = lff.rows.size();
    lff.rows.push_back(static_cast<std::int32_t>(k));
    lff.values.push_back(0.0);
    double diagonal = 0;
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      const std::uint32_t j = t.neighbors[e];
      const double w = model.edgeWeights[e];
      diagonal += w;
      if (mask[j]) {
        coupling.push_back({static_cast<std::uint32_t>(k), j, w});
      } else if (freeIndex[j] > static_cast<std::int32_t>(k)) {
        lff.rows.push_back(freeIndex[j]);
        lff.values.push_back(-w);
      }
    }
    lff.values[diagonalAt] = diagonal;
    lff.start.push_back(static_cast<std::int32_t>(lff.rows.size()));
  }

  auto finish = [&](auto system, auto&& factor) -> Result<std::shared_ptr<const System>> {
    system->freeVertices_ = std::move(freeVertices);
    system->constrained_ = std::move(mask);
    system->coupling_ = std::move(coupling);
    if (auto r = factor(*system); !r) return r.error();
    system->factorizeMs_ = msSince(start);
    system->matrixNonZeros_ = lff.rows.size();
    system->matrixPattern_ = lff.pattern();
    system->lowerStart_ = std::move(lff.start);
    system->lowerRows_ = std::move(lff.rows);
    system->lowerValues_ = std::move(lff.values);
    return std::shared_ptr<const System>(std::move(system));
  };

#ifdef ARAP_HAVE_CHOLMOD
  if (kind != SolverKind::Eigen) {
    const detail::CholmodThreadScope threads;
    // An ordering computed here counts in factorizeMs (measured from `start`).
    const bool orderHere = !ordering;
    if (orderHere) ordering = computeOrdering(model, OrderingMethod::Auto, options);
    std::vector<std::int32_t> order;
    if (!ordering->order.empty()) {
      order.reserve(nf);
      for (const std::int32_t v : ordering->order)
        if (freeIndex[static_cast<std::size_t>(v)] >= 0)
          order.push_back(freeIndex[static_cast<std::size_t>(v)]);
    }
    // Measured on the bend benchmark (2 cores): below some 40k unknowns CHOLMOD's simplicial
    // LLᵀ factors 3–5× faster than its supernodal one and solves faster too (supernodes of a
    // surface Laplacian that small are too thin for BLAS to pay off); above, supernodal wins
    // the factorization.
    const bool supernodal =
        kind == SolverKind::Cholmod || (kind == SolverKind::Auto && nf >= kSimplicialBelow);
    // As many partitions as the budget allows, fewer where a cut does not pay or a leaf's
    // separator did not stay last; L_ff whole where none does.
    for (std::size_t count = std::min<std::size_t>(options.partitions(), ordering->partitions);
         count >= 2; count /= 2) {
      auto parts = freeParts(*ordering, order, freeVertices, count, options);
      if (!parts) continue;
      auto partitioned = std::make_unique<PartitionedSystem>(count);
      if (auto r = partitioned->factor(lff, *parts, kind, options.leafSupernodalFrom); r) {
        partitioned->orderingMs_ = orderHere ? ordering->ms : 0;
        partitioned->orderingName_ = ordering->method;
        return finish(std::move(partitioned), [](PartitionedSystem&) { return Result<void>{}; });
      } else if (r.error().message == kNotPositiveDefinite) {
        return r.error();
      }
    }
    auto system = std::make_unique<CholmodSystem>();
    system->solverName_ = supernodal ? "cholmod-supernodal" : "cholmod-simplicial";
    system->orderingMs_ = orderHere ? ordering->ms : 0;
    system->orderingName_ = order.empty() ? "amd" : ordering->method;
    return finish(std::move(system),
                  [&](CholmodSystem& s) { return s.factor(lff, std::move(order), supernodal); });
  }
#else
  if (kind == SolverKind::Cholmod || kind == SolverKind::CholmodSimplicial)
    return makeError("this build has no CHOLMOD");
  if (kind == SolverKind::Auto) logFallbackOnce();
  (void)ordering;
#endif
  auto system = std::make_unique<EigenSystem>();
  system->solverName_ = "eigen-simplicial-ldlt";
  system->orderingName_ = "amd";
  return finish(std::move(system), [&](EigenSystem& s) { return s.factor(lff); });
}

}  // namespace arap

// The global step (Sorkine & Alexa 2007, eq. 9): L_ff p_f = b_f − L_fc x_c.
//
// CHOLMOD is called directly rather than through Eigen's wrapper, which allocates and copies
// the right-hand side and the solution on every solve: here L_ff is assembled straight into
// CHOLMOD's compressed-column form, the fill-reducing ordering comes from the mesh (computed
// once, see computeOrdering) and cholmod_solve2 reuses its workspaces, so a solve allocates
// nothing.
#include "arap/system.hpp"

#include <array>
#include <cassert>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <span>
#include <string>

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
// Vertices from which the Auto ordering cuts the mesh in two (see computeOrdering), and the
// largest separator a HalvesSystem takes (its block of the factor is dense).
constexpr std::size_t kCutFrom = 40000;
constexpr std::size_t kMaxSeparator = 3000;

double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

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

// L_ff in the order half 0, half 1, separator S, where no edge joins the halves:
//
//   K = | K_00   0    K_0S |        L = | L_00   0     0  |
//       |  0    K_11  K_1S |            |  0    L_11   0  |
//       | K_S0  K_S1  K_SS |            | L_S0  L_S1  L_S |
//
// Each half h is factored on its own thread as the principal submatrix M_h of K on h ∪ S, with
// S last: CHOLMOD's factor of M_h holds L_hh, L_Sh and a last block L'_h with
// L'_h L'_hᵀ = K_SS − L_Sh L_Shᵀ. The separator's block of L then comes from the dense
//
//   L_S L_Sᵀ = K_SS − L_S0 L_S0ᵀ − L_S1 L_S1ᵀ = L'_0 L'_0ᵀ + L'_1 L'_1ᵀ − K_SS,
//
// small beside the halves (544 of 111k unknowns on igea). A solve runs each half's forward
// substitution on its own thread, the separator's dense solve, then the halves' back
// substitutions, over the CHOLMOD factors as they are (their S rows index the separator).
class HalvesSystem final : public System {
 public:
  HalvesSystem() {
    for (Half& half : halves_) startQuiet(half.common);
  }
  ~HalvesSystem() override {
    for (Half& half : halves_) {
      cholmod_free_factor(&half.factor, &half.common);
      cholmod_finish(&half.common);
    }
  }
  HalvesSystem(const HalvesSystem&) = delete;
  HalvesSystem& operator=(const HalvesSystem&) = delete;

  /// `parts`: the free indices of half 0, half 1 and the separator, each in elimination order.
  Result<void> factor(const LowerColumns& a, const std::array<std::vector<std::int32_t>, 3>& parts,
                      SolverKind kind) {
    separator_ = parts[2];
    const std::size_t s = separator_.size();
    std::array<Result<void>, 2> done{};
    detail::ThreadPool::shared().forChunks(2, 1, [&](std::int64_t h, std::int64_t, unsigned) {
      const detail::CholmodThreadScope threads;  // a worker's own OpenMP setting
      done[static_cast<std::size_t>(h)] = factorHalf(a, parts, static_cast<std::size_t>(h), kind);
    });
    for (const auto& r : done)
      if (!r) return r.error();

    // K_SS, dense (lower), from the separator's columns of `a`.
    std::vector<std::int32_t> position(a.n, -1);
    for (std::size_t q = 0; q < s; ++q)
      position[static_cast<std::size_t>(separator_[q])] = static_cast<std::int32_t>(q);
    Eigen::MatrixXd schur = halves_[0].update + halves_[1].update;
    for (std::size_t q = 0; q < s; ++q) {
      const auto c = static_cast<std::size_t>(separator_[q]);
      for (auto e = a.start[c]; e < a.start[c + 1]; ++e)
        if (const std::int32_t r = position[static_cast<std::size_t>(a.rows[e])]; r >= 0)
          schur(std::max<std::int32_t>(r, static_cast<std::int32_t>(q)),
                std::min<std::int32_t>(r, static_cast<std::int32_t>(q))) -= a.values[e];
    }
    for (Half& half : halves_) half.update = {};
    schur_.compute(schur);
    if (schur_.info() != Eigen::Success) return makeError(kNotPositiveDefinite);
    for (const Half& half : halves_) factorNonZeros_ += half.ownNonZeros;
    factorNonZeros_ += s * (s + 1) / 2;
    solverName_ = halves_[0].supernodal || halves_[1].supernodal ? "cholmod-supernodal-halves"
                                                                 : "cholmod-simplicial-halves";
    separatorRhs_.resize(static_cast<Eigen::Index>(s), 3);
    return {};
  }

  void solve(const FreeVectors& b, FreeVectors& x) const override {
    assert(static_cast<std::size_t>(b.rows()) == freeCount());
    x.resize(b.rows(), 3);
    auto& pool = detail::ThreadPool::shared();
    pool.forChunks(2, 1, [&](std::int64_t h, std::int64_t, unsigned) {
      forward(halves_[static_cast<std::size_t>(h)], b);
    });
    // The separator's right-hand side less L_S0 y_0 + L_S1 y_1 (the halves' S rows hold it).
    for (std::size_t q = 0; q < separator_.size(); ++q)
      for (int d = 0; d < 3; ++d)
        separatorRhs_(static_cast<Eigen::Index>(q), d) = b(separator_[q], d);
    for (const Half& half : halves_)
      for (std::size_t q = 0; q < separator_.size(); ++q)
        for (int d = 0; d < 3; ++d)
          separatorRhs_(half.separatorIndex[q], d) += half.work[3 * (half.n + q) + d];
    schur_.solveInPlace(separatorRhs_);
    for (std::size_t q = 0; q < separator_.size(); ++q)
      x.row(separator_[q]) = separatorRhs_.row(static_cast<Eigen::Index>(q));
    pool.forChunks(2, 1, [&](std::int64_t h, std::int64_t, unsigned) {
      backward(halves_[static_cast<std::size_t>(h)], x);
    });
  }

  SparsityImage factorImage() const override {
    // Half 0's columns first, then half 1's, then the separator's dense block.
    const std::size_t first = halves_[0].n + halves_[1].n;
    PatternBinner bin(freeCount());
    std::size_t offset = 0;
    for (const Half& half : halves_) {
      const auto [p, rows, nz, values] = FactorColumns(*half.factor);
      for (std::size_t col = 0; col < half.n; ++col)
        for (int e = p[col]; e < p[col] + nz[col]; ++e) {
          const auto r = static_cast<std::size_t>(rows[e]);
          bin.add(r < half.n ? offset + r
                             : first + static_cast<std::size_t>(half.separatorIndex[r - half.n]),
                  offset + col);
        }
      offset += half.n;
    }
    for (std::size_t col = 0; col < separator_.size(); ++col)
      for (std::size_t r = col; r < separator_.size(); ++r) bin.add(first + r, first + col);
    return bin.take();
  }

 private:
  struct Half {
    cholmod_common common{};
    cholmod_factor* factor = nullptr;  // of M_h: the half's n columns, then the separator's
    std::size_t n = 0;
    std::vector<std::int32_t> freeIndex;       // n: free index of factor column j
    std::vector<std::int32_t> separatorIndex;  // s: separator index of factor column n + q
    std::size_t ownNonZeros = 0;               // in the half's n columns
    bool supernodal = false;                   // how it was factored
    Eigen::MatrixXd update;                    // L'_h L'_hᵀ (lower), while factoring
    mutable std::vector<double> work;          // (n + s) × 3, one row per factor column
  };

  Result<void> factorHalf(const LowerColumns& a,
                          const std::array<std::vector<std::int32_t>, 3>& parts, std::size_t h,
                          SolverKind kind) {
    Half& half = halves_[h];
    half.n = parts[h].size();
    const std::size_t s = parts[2].size();
    std::vector<std::int32_t> selected(parts[h]);
    selected.insert(selected.end(), parts[2].begin(), parts[2].end());
    std::vector<std::int32_t> position(a.n, -1);
    const LowerColumns m = principal(a, selected, position);
    std::vector<std::int32_t> order(selected.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<std::int32_t>(k);
    const bool supernodal =
        kind == SolverKind::Cholmod || (kind == SolverKind::Auto && half.n >= kSimplicialBelow);
    half.supernodal = supernodal;
    auto factor = factorLower(m, order, supernodal, half.common);
    if (!factor) return factor.error();
    half.factor = *factor;

    // CHOLMOD postorders the elimination tree; the separator, an ancestor of every column that
    // reaches it, stays last unless part of the half does not reach it at all. Refuse that
    // (the caller then factors L_ff whole).
    const auto* perm = static_cast<const int*>(half.factor->Perm);
    half.freeIndex.resize(half.n);
    half.separatorIndex.resize(s);
    for (std::size_t j = 0; j < half.n + s; ++j) {
      const auto local = static_cast<std::size_t>(perm[j]);
      if ((j < half.n) != (local < half.n)) return makeError("the separator did not stay last");
      if (j < half.n)
        half.freeIndex[j] = selected[local];
      else
        half.separatorIndex[j - half.n] = static_cast<std::int32_t>(local - half.n);
    }
    // L'_h, scattered to separator indices (rows) and factor columns, then L'_h L'_hᵀ.
    const auto [p, rows, nz, values] = FactorColumns(*half.factor);
    Eigen::MatrixXd last =
        Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(s));
    for (std::size_t q = 0; q < s; ++q) {
      const std::size_t col = half.n + q;
      for (int e = p[col]; e < p[col] + nz[col]; ++e)
        last(half.separatorIndex[static_cast<std::size_t>(rows[e]) - half.n],
             static_cast<Eigen::Index>(q)) = values[e];
    }
    half.update = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(s));
    half.update.selfadjointView<Eigen::Lower>().rankUpdate(last);
    // The conversion from supernodal form keeps the zeros that relaxed supernodes store (a
    // fifth of the half's columns on igea): drop them from the half's columns, which leaves
    // the factor unpacked (a column's entries start at p[j] and number nz[j]) and every solve
    // with less to read. The diagonal, first in each column, is not zero.
    for (std::size_t col = 0; col < half.n; ++col) {
      int kept = p[col];
      for (int e = p[col]; e < p[col] + nz[col]; ++e)
        if (values[e] != 0.0) {
          rows[kept] = rows[e];
          values[kept++] = values[e];
        }
      nz[col] = kept - p[col];
      half.ownNonZeros += static_cast<std::size_t>(nz[col]);
    }
    half.work.assign(3 * (half.n + s), 0.0);
    return {};
  }

  // y_h = L_hh⁻¹ b_h, leaving −L_Sh y_h in the separator's rows of the half's work.
  static void forward(const Half& half, const FreeVectors& b) {
    const auto [p, rows, nz, values] = FactorColumns(*half.factor);
    double* w = half.work.data();
    for (std::size_t j = 0; j < half.n; ++j)
      for (int d = 0; d < 3; ++d) w[3 * j + d] = b(half.freeIndex[j], d);
    std::fill(w + 3 * half.n, w + half.work.size(), 0.0);
    for (std::size_t j = 0; j < half.n; ++j) {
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

  // x_h = L_hhᵀ⁻¹ (y_h − L_Shᵀ x_S), with x_S already in x.
  void backward(const Half& half, FreeVectors& x) const {
    const auto [p, rows, nz, values] = FactorColumns(*half.factor);
    double* w = half.work.data();
    for (std::size_t q = 0; q < separator_.size(); ++q)
      for (int d = 0; d < 3; ++d)
        w[3 * (half.n + q) + d] = separatorRhs_(half.separatorIndex[q], d);
    for (std::size_t j = half.n; j-- > 0;) {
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
      for (int d = 0; d < 3; ++d) x(half.freeIndex[j], d) = w[3 * j + d];
    }
  }

  std::array<Half, 2> halves_;
  std::vector<std::int32_t> separator_;   // free indices of the separator
  Eigen::LLT<Eigen::MatrixXd> schur_;     // L_S
  mutable Eigen::MatrixXd separatorRhs_;  // s × 3: the separator's right-hand side, then x_S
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

// The free indices of half 0, half 1 and the separator, each in elimination order, when a
// Halves ordering splits this free set usefully: each half keeps at least a fifth of it and
// the separator is small enough that its dense block costs little beside the halves.
std::optional<std::array<std::vector<std::int32_t>, 3>> freeParts(
    const Ordering& ordering, const std::vector<std::int32_t>& order,
    const std::vector<std::uint32_t>& freeVertices) {
  if (ordering.part.empty()) return std::nullopt;
  std::array<std::vector<std::int32_t>, 3> parts;
  for (const std::int32_t k : order)
    parts[ordering.part[freeVertices[static_cast<std::size_t>(k)]]].push_back(k);
  const std::size_t nf = freeVertices.size();
  const std::size_t s = parts[2].size();
  if (std::min(parts[0].size(), parts[1].size()) * 5 < nf || s == 0 || s > kMaxSeparator ||
      s * 16 > nf)
    return std::nullopt;
  return parts;
}

// Cuts the mesh in two by the plane through the median vertex across the bounding box's
// longest axis; the separator is the vertices of the lower side with a neighbour on the other,
// so no edge joins what is left of the two sides. Returns 0, 1 or 2 (separator) per vertex.
std::vector<std::uint8_t> cutInTwo(const ArapModel& model) {
  const Positions& p = model.rest.positions;
  const Topology& t = model.topology;
  const std::size_t n = t.vertexCount();
  Eigen::Index axis = 0;
  (p.colwise().maxCoeff() - p.colwise().minCoeff()).maxCoeff(&axis);
  std::vector<std::uint32_t> byCoordinate(n);
  for (std::uint32_t v = 0; v < n; ++v) byCoordinate[v] = v;
  const auto middle = byCoordinate.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(byCoordinate.begin(), middle, byCoordinate.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return p(a, axis) < p(b, axis); });
  std::vector<std::uint8_t> part(n, 0);
  for (auto it = middle; it != byCoordinate.end(); ++it) part[*it] = 1;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (part[v] != 0) continue;
    for (std::uint32_t e = t.offsets[v]; e < t.offsets[v + 1]; ++e)
      if (part[t.neighbors[e]] == 1) {
        part[v] = 2;
        break;
      }
  }
  return part;
}

// AMD on the two halves of a cut (in parallel), then the separator: the order of a Halves
// ordering. Empty when CHOLMOD fails.
std::vector<std::int32_t> orderHalves(const LowerColumns& pattern,
                                      const std::vector<std::uint8_t>& part) {
  std::array<std::vector<std::int32_t>, 3> members;
  for (std::uint32_t v = 0; v < part.size(); ++v)
    members[part[v]].push_back(static_cast<std::int32_t>(v));
  std::array<bool, 2> ok{};
  detail::ThreadPool::shared().forChunks(2, 1, [&](std::int64_t h, std::int64_t, unsigned) {
    const detail::CholmodThreadScope threads;
    auto& half = members[static_cast<std::size_t>(h)];
    std::vector<std::int32_t> position(pattern.n, -1);
    const LowerColumns sub = principal(pattern, half, position);
    cholmod_common common;
    startQuiet(common);
    cholmod_sparse view = viewOf(sub, true);
    std::vector<std::int32_t> local(sub.n);
    ok[static_cast<std::size_t>(h)] =
        sub.n == 0 || cholmod_amd(&view, nullptr, 0, local.data(), &common);
    cholmod_finish(&common);
    for (auto& k : local) k = half[static_cast<std::size_t>(k)];
    half = std::move(local);
  });
  if (!ok[0] || !ok[1]) return {};
  std::vector<std::int32_t> order;
  order.reserve(part.size());
  for (const auto& m : members) order.insert(order.end(), m.begin(), m.end());
  return order;
}

#endif  // ARAP_HAVE_CHOLMOD

}  // namespace

std::shared_ptr<const Ordering> computeOrdering(const ArapModel& model, OrderingMethod method) {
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
  // (on the halves, from kCutFrom vertices).
  bool done = false;
  // Measured on igea (`arap bench`, 2 cores, medians of 5): AMD on the two halves in parallel
  // (ordering 88–92 → 40–53 ms) and the halves factored on two threads (see HalvesSystem)
  // took the cold factorization from 461–467 to 296–411 ms and a refactorization from 301–312
  // to 226–284 ms, with 1 % more non-zeros in the factor; the cut itself takes about 3 ms.
  if (method == OrderingMethod::Halves || (method == OrderingMethod::Auto && a.n >= kCutFrom)) {
    auto part = cutInTwo(model);
    if (auto halves = orderHalves(a, part); !halves.empty()) {
      order = std::move(halves);
      ordering->part = std::move(part);
      ordering->method = "halves+amd";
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
                                                    std::shared_ptr<const Ordering> ordering) {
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
    if (orderHere) ordering = computeOrdering(model);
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
    if (auto parts = freeParts(*ordering, order, freeVertices); parts) {
      auto halves = std::make_unique<HalvesSystem>();
      if (auto r = halves->factor(lff, *parts, kind); r) {
        halves->orderingMs_ = orderHere ? ordering->ms : 0;
        halves->orderingName_ = ordering->method;
        return finish(std::move(halves), [](HalvesSystem&) { return Result<void>{}; });
      } else if (r.error().message == kNotPositiveDefinite) {
        return r.error();
      }
      // Otherwise (the separator did not stay last) factor L_ff whole, below.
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

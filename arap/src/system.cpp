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
#include <string>

#include "arap/trace.hpp"
#include "parallel.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#ifdef ARAP_HAVE_CHOLMOD
#include <cholmod.h>
#include <dlfcn.h>
#endif

namespace arap {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Free vertices below which Auto takes CHOLMOD's simplicial factorization (see build()).
constexpr std::size_t kSimplicialBelow = 40000;
// Free vertices from which a solve runs in two lanes (see CholmodSystem::solve).
constexpr std::size_t kSplitSolveFrom = 40000;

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
  std::vector<double> values;

  SparsityImage pattern() const {
    PatternBinner bin(n);
    for (std::size_t col = 0; col < n; ++col)
      for (auto k = start[col]; k < start[col + 1]; ++k)
        bin.add(static_cast<std::size_t>(rows[k]), col);
    return bin.take();
  }
};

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
  s.x = patternOnly ? nullptr : const_cast<double*>(a.values.data());
  s.stype = -1;  // symmetric, lower triangle stored
  s.itype = CHOLMOD_INT;
  s.xtype = patternOnly ? CHOLMOD_PATTERN : CHOLMOD_REAL;
  s.dtype = CHOLMOD_DOUBLE;
  s.sorted = 1;
  s.packed = 1;
  return s;
}

// Debian's CHOLMOD opens an OpenMP parallel region (with a fixed thread count, so
// OMP_NUM_THREADS does not reach it) around small scatter loops of every supernode of a
// supernodal factorization. On igea (134k vertices, 12k supernodes) the wake-ups and futex
// calls of those regions cost a fifth of the factorization: 750 → 595 ms on 2 cores with them
// serialized. Nothing else here uses OpenMP (the BLAS is OpenBLAS's pthread build), so make
// every OpenMP region inactive, once, through the runtime CHOLMOD loaded; a CHOLMOD without
// OpenMP has no such runtime and nothing happens.
void serializeCholmodOpenMp() {
  static std::once_flag once;
  std::call_once(once, [] {
    using SetLevels = void (*)(int);
    if (void* f = dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"))
      reinterpret_cast<SetLevels>(f)(0);
  });
}

void startQuiet(cholmod_common& c) {
  serializeCholmodOpenMp();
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
    common_.supernodal = supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
    // LLᵀ (as the factor's pattern is shown), packed and in column order, simplicial even
    // after a supernodal factorization (see below).
    common_.final_asis = 0;
    common_.final_super = 0;
    common_.final_ll = 1;
    common_.final_pack = 1;
    common_.final_monotonic = 1;
    common_.nmethods = 1;
    common_.method[0].ordering = order.empty() ? CHOLMOD_AMD : CHOLMOD_GIVEN;
    common_.postorder = 1;
    cholmod_sparse view = viewOf(a, false);
    factor_ =
        cholmod_analyze_p(&view, order.empty() ? nullptr : order.data(), nullptr, 0, &common_);
    if (!factor_) return makeError("CHOLMOD could not analyse L_ff (out of memory?)");
    const int ok = cholmod_factorize(&view, factor_, &common_);
    if (!ok || common_.status == CHOLMOD_NOT_POSDEF || factor_->minor < factor_->n)
      return makeError(kNotPositiveDefinite);
    factorNonZeros_ = static_cast<std::size_t>(common_.lnz);
    // Supernodal factors solve through BLAS calls on each supernode, which for three
    // right-hand sides cost more than they save: measured on igea (134k vertices) the simplicial
    // solve of the same factor is about twice as fast. So keep the supernodal factorization's
    // speed and solve with the factor in simplicial form (an O(nnz) copy, once per factor).
    if (factor_->is_super && !cholmod_change_factor(CHOLMOD_REAL, 1, 0, 1, 1, factor_, &common_))
      return makeError("CHOLMOD could not convert the factor (out of memory?)");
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

}  // namespace

std::shared_ptr<const Ordering> computeOrdering(const ArapModel& model, OrderingMethod method) {
  trace::Scope span("ordering", "solve");
  auto ordering = std::make_shared<Ordering>();
  ordering->method = "none";
#ifdef ARAP_HAVE_CHOLMOD
  const auto start = std::chrono::steady_clock::now();
  const LowerColumns a = fullLaplacianPattern(model.topology);
  if (a.n == 0) return ordering;
  cholmod_common common;
  startQuiet(common);
  cholmod_sparse view = viewOf(a, true);
  std::vector<std::int32_t> order(a.n);
  // Measured on the bend benchmark (2 cores, cotan_clamped, igea 134k vertices): METIS leaves
  // a quarter less fill than AMD (4.2M against 5.8M non-zeros) and solves a third faster, but
  // orders five times slower, which costs more than it saves on a cold start; Auto takes AMD.
  bool done = false;
  if (method == OrderingMethod::Metis) {
    done = cholmod_metis(&view, nullptr, 0, 1, order.data(), &common) != 0;
    if (done) ordering->method = "metis";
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

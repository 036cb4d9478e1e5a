// The global step (Sorkine & Alexa 2007, eq. 9): L_ff p_f = b_f − L_fc x_c. This file
// assembles L_ff and L_fc from the model's weights and picks a factor (factors.hpp lists the
// files of each part).
#include "arap/system.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "arap/trace.hpp"
#include "factors.hpp"
#include "parallel.hpp"
#include "stopwatch.hpp"
#include "thread_settings.hpp"

namespace arap {

namespace {

using detail::LowerColumns;
using detail::msSince;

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

#ifndef ARAP_HAVE_CHOLMOD
void logFallbackOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::fprintf(stderr, "solver: CHOLMOD is not in this build; using Eigen's SimplicialLDLT\n");
  });
}
#endif

}  // namespace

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

void System::multiply(const FreeVectors& a, FreeVectors& out) const {
  assert(static_cast<std::size_t>(a.rows()) == freeCount());
  const std::size_t n = freeCount();
  std::call_once(rowsOnce_, [&] {
    // Row k holds column k of the lower triangle and row k of it (the transpose's column).
    rowStart_.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto begin = static_cast<std::size_t>(lowerStart_[k]);
      const auto end = static_cast<std::size_t>(lowerStart_[k + 1]);
      rowStart_[k + 1] += static_cast<std::int32_t>(end - begin);
      for (std::size_t e = begin + 1; e < end; ++e)
        ++rowStart_[static_cast<std::size_t>(lowerRows_[e]) + 1];
    }
    for (std::size_t k = 0; k < n; ++k) rowStart_[k + 1] += rowStart_[k];
    rowColumns_.resize(static_cast<std::size_t>(rowStart_[n]));
    rowValues_.resize(rowColumns_.size());
    std::vector<std::int32_t> fill(rowStart_.begin(), rowStart_.end() - 1);
    auto put = [&](std::size_t row, std::int32_t column, double value) {
      const auto at = static_cast<std::size_t>(fill[row]++);
      rowColumns_[at] = column;
      rowValues_[at] = value;
    };
    for (std::size_t k = 0; k < n; ++k) {
      const auto begin = static_cast<std::size_t>(lowerStart_[k]);
      const auto end = static_cast<std::size_t>(lowerStart_[k + 1]);
      for (std::size_t e = begin; e < end; ++e) {
        put(k, lowerRows_[e], lowerValues_[e]);
        if (e != begin)
          put(static_cast<std::size_t>(lowerRows_[e]), static_cast<std::int32_t>(k),
              lowerValues_[e]);
      }
    }
  });
  out.resize(a.rows(), 3);
  const double* pa = a.data();
  double* po = out.data();
  detail::ThreadPool::shared().forChunks(
      static_cast<std::int64_t>(n), 4096, [&](std::int64_t first, std::int64_t last, unsigned) {
        for (auto k = static_cast<std::size_t>(first); k < static_cast<std::size_t>(last); ++k) {
          double x = 0, y = 0, z = 0;
          const auto end = static_cast<std::size_t>(rowStart_[k + 1]);
          for (auto e = static_cast<std::size_t>(rowStart_[k]); e < end; ++e) {
            const auto c = static_cast<std::size_t>(rowColumns_[e]);
            const double w = rowValues_[e];
            x += w * pa[c];
            y += w * pa[c + n];
            z += w * pa[c + 2 * n];
          }
          po[k] = x;
          po[k + n] = y;
          po[k + 2 * n] = z;
        }
      });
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

  // A factory's system (factored, named) gets the assembly's arrays and the timings.
  auto finish = [&](Result<std::unique_ptr<System>> factored, double orderingMs,
                    std::string orderingName) -> Result<std::shared_ptr<const System>> {
    if (!factored) return factored.error();
    std::unique_ptr<System> system = std::move(*factored);
    system->freeVertices_ = std::move(freeVertices);
    system->constrained_ = std::move(mask);
    system->coupling_ = std::move(coupling);
    system->orderingMs_ = orderingMs;
    system->orderingName_ = std::move(orderingName);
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
    const double orderingMs = orderHere ? ordering->ms : 0;
    std::vector<std::int32_t> order;
    if (!ordering->order.empty()) {
      order.reserve(nf);
      for (const std::int32_t v : ordering->order)
        if (freeIndex[static_cast<std::size_t>(v)] >= 0)
          order.push_back(freeIndex[static_cast<std::size_t>(v)]);
    }
    // As many partitions as the budget allows, fewer where a cut does not pay or a leaf's
    // separator did not stay last; L_ff whole where none does. A failure of one (not positive
    // definite, out of memory) is final: a principal block or Schur complement of a positive
    // definite matrix is positive definite, so the whole would fail too.
    for (std::size_t count = std::min<std::size_t>(options.partitions(), ordering->partitions);
         count >= 2; count /= 2) {
      auto parts = detail::freeParts(*ordering, order, freeVertices, count, options);
      if (!parts) continue;
      auto partitioned = detail::factorPartitioned(lff, *parts, kind, options.leafSupernodalFrom);
      if (!partitioned || *partitioned)
        return finish(std::move(partitioned), orderingMs, ordering->method);
    }
    // Measured on the bend benchmark (2 cores): below some 40k unknowns (simplicialBelow)
    // CHOLMOD's simplicial LLᵀ factors 3–5× faster than its supernodal one and solves faster
    // too (supernodes of a surface Laplacian that small are too thin for BLAS to pay off);
    // above, supernodal wins the factorization.
    const bool supernodal =
        kind == SolverKind::Cholmod || (kind == SolverKind::Auto && nf >= options.simplicialBelow);
    std::string orderingName = order.empty() ? "amd" : ordering->method;
    return finish(detail::factorWhole(lff, std::move(order), supernodal, options.splitSolveFrom),
                  orderingMs, std::move(orderingName));
  }
#else
  if (kind == SolverKind::Cholmod || kind == SolverKind::CholmodSimplicial)
    return makeError("this build has no CHOLMOD");
  if (kind == SolverKind::Auto) logFallbackOnce();
  (void)ordering;
#endif
  return finish(detail::factorWithEigen(lff), 0, "amd");
}

}  // namespace arap

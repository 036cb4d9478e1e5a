// Fill-reducing orderings of the mesh's Laplacian, and the plane cut behind partitioned
// factors (see Ordering in arap/system.hpp).
#include <algorithm>
#include <chrono>
#include <thread>

#include "arap/trace.hpp"
#include "cholmod_support.hpp"
#include "factors.hpp"
#include "parallel.hpp"
#include "stopwatch.hpp"
#include "thread_settings.hpp"

namespace arap {

namespace {

using detail::LowerColumns;
using detail::msSince;
#ifdef ARAP_HAVE_CHOLMOD
using detail::fullLaplacianPattern;
using detail::principal;
using detail::startQuiet;
using detail::viewOf;
#endif

#ifdef ARAP_HAVE_CHOLMOD  // the ordering and the cut are CHOLMOD's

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

}  // namespace arap

// L_ff in compressed lower columns: principal submatrices (the partitions' blocks) and the
// whole Laplacian's pattern (for ordering).
#include <algorithm>

#include "factors.hpp"

namespace arap::detail {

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

}  // namespace arap::detail

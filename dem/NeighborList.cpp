#include "dem/NeighborList.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace seeddem::dem {
namespace {

inline bool isCandidate(const NeighborInput& in, int32_t i, int32_t j) {
  if (in.body[static_cast<size_t>(i)] == in.body[static_cast<size_t>(j)]) return false;
  const double c = in.radius[static_cast<size_t>(i)] + in.radius[static_cast<size_t>(j)] + in.skin;
  return (in.x[static_cast<size_t>(i)] - in.x[static_cast<size_t>(j)]).squaredNorm() < c * c;
}

}  // namespace

void findPairsBruteForce(const NeighborInput& in, std::vector<SpherePair>& out) {
  out.clear();
  const auto n = static_cast<int32_t>(in.x.size());
  for (int32_t i = 0; i < n; ++i)
    for (int32_t j = i + 1; j < n; ++j)
      if (isCandidate(in, i, j)) out.push_back({i, j});
}

void findPairsCellGrid(const NeighborInput& in, std::vector<SpherePair>& out, int threads) {
  out.clear();
  const auto n = static_cast<int32_t>(in.x.size());
  if (n < 2) return;
  Vec3 lo = in.x[0], hi = in.x[0];
  double rmax = 0.0;
  for (int32_t i = 0; i < n; ++i) {
    lo = lo.cwiseMin(in.x[static_cast<size_t>(i)]);
    hi = hi.cwiseMax(in.x[static_cast<size_t>(i)]);
    rmax = std::max(rmax, in.radius[static_cast<size_t>(i)]);
  }
  // Any candidate pair is at most 2 rmax + skin apart, so it lies in the same
  // or an adjacent cell. Coarsen the grid if it would have far more cells than
  // spheres (sparse scenes), which keeps memory O(N).
  double h = 2.0 * rmax + in.skin;
  std::array<int64_t, 3> dim{};
  for (;;) {
    int64_t cells = 1;
    for (int d = 0; d < 3; ++d) {
      dim[d] = std::max<int64_t>(1, static_cast<int64_t>(std::floor((hi[d] - lo[d]) / h)) + 1);
      cells *= dim[d];
    }
    if (cells <= 8 * static_cast<int64_t>(n) + 64) break;
    h *= 1.5;
  }
  const int64_t ncell = dim[0] * dim[1] * dim[2];
  std::vector<int64_t> cell_of(static_cast<size_t>(n));
  std::vector<int32_t> start(static_cast<size_t>(ncell + 1), 0);
  auto coord = [&](const Vec3& p, int d) {
    return std::min<int64_t>(dim[d] - 1, std::max<int64_t>(0, static_cast<int64_t>((p[d] - lo[d]) / h)));
  };
  for (int32_t i = 0; i < n; ++i) {
    const Vec3& p = in.x[static_cast<size_t>(i)];
    const int64_t c = (coord(p, 2) * dim[1] + coord(p, 1)) * dim[0] + coord(p, 0);
    cell_of[static_cast<size_t>(i)] = c;
    ++start[static_cast<size_t>(c + 1)];
  }
  for (int64_t c = 0; c < ncell; ++c) start[static_cast<size_t>(c + 1)] += start[static_cast<size_t>(c)];
  std::vector<int32_t> sorted(static_cast<size_t>(n));
  {
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (int32_t i = 0; i < n; ++i) sorted[static_cast<size_t>(fill[static_cast<size_t>(cell_of[static_cast<size_t>(i)])]++)] = i;
  }
  // Centres, radii and bodies in cell order, so that a cell's spheres are
  // read from contiguous memory in the search below (the same tests on the
  // same values as isCandidate: the output is the same list).
  struct CellSphere {
    Vec3 x;
    double r;
    int32_t index, body;
  };
  std::vector<CellSphere> cs(static_cast<size_t>(n));
  for (size_t k = 0; k < cs.size(); ++k) {
    const auto i = static_cast<size_t>(sorted[k]);
    cs[k] = {in.x[i], in.radius[i], sorted[k], in.body[i]};
  }

  // Fixed blocks of spheres (independent of the thread count), each with its
  // own output, concatenated in block order: deterministic.
  constexpr int32_t kBlock = 512;
  const int32_t nblocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<SpherePair>> block_out(static_cast<size_t>(nblocks));
  const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
  for (int32_t b = 0; b < nblocks; ++b) {
    auto& bo = block_out[static_cast<size_t>(b)];
    std::vector<int32_t> js;
    const int32_t end = std::min(n, (b + 1) * kBlock);
    for (int32_t i = b * kBlock; i < end; ++i) {
      js.clear();
      const Vec3& p = in.x[static_cast<size_t>(i)];
      const double ri = in.radius[static_cast<size_t>(i)];
      const int32_t bi = in.body[static_cast<size_t>(i)];
      const int64_t cx = coord(p, 0), cy = coord(p, 1), cz = coord(p, 2);
      for (int64_t z = std::max<int64_t>(0, cz - 1); z <= std::min(dim[2] - 1, cz + 1); ++z)
        for (int64_t y = std::max<int64_t>(0, cy - 1); y <= std::min(dim[1] - 1, cy + 1); ++y) {
          // The three cells x-1 .. x+1 of a row are contiguous in cell order.
          const int64_t row = (z * dim[1] + y) * dim[0];
          const int64_t c0 = row + std::max<int64_t>(0, cx - 1), c1 = row + std::min(dim[0] - 1, cx + 1);
          for (int32_t k = start[static_cast<size_t>(c0)]; k < start[static_cast<size_t>(c1 + 1)]; ++k) {
            const CellSphere& q = cs[static_cast<size_t>(k)];
            if (q.index <= i || q.body == bi) continue;
            const double c = ri + q.r + in.skin;  // summed as isCandidate sums it
            if ((p - q.x).squaredNorm() < c * c) js.push_back(q.index);
          }
        }
      std::sort(js.begin(), js.end());
      for (int32_t j : js) bo.push_back({i, j});
    }
  }
  size_t total = 0;
  for (const auto& bo : block_out) total += bo.size();
  out.reserve(total);
  for (const auto& bo : block_out) out.insert(out.end(), bo.begin(), bo.end());
}

}  // namespace seeddem::dem

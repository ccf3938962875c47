// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/spatial_reorder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <tbb/parallel_sort.h>

#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

constexpr int kBits = 21;

// Skilling's transform ("Programming the Hilbert curve", 2004): axes to the transposed
// Hilbert index, whose bits interleaved give the curve position.
uint64_t HilbertFromAxes(uint32_t x[3]) {
  const uint32_t m = 1u << (kBits - 1);
  for (uint32_t q = m; q > 1; q >>= 1) {
    const uint32_t p = q - 1;
    for (int i = 0; i < 3; ++i) {
      if (x[i] & q) {
        x[0] ^= p;
      } else {
        const uint32_t t = (x[0] ^ x[i]) & p;
        x[0] ^= t;
        x[i] ^= t;
      }
    }
  }
  for (int i = 1; i < 3; ++i) x[i] ^= x[i - 1];
  uint32_t t = 0;
  for (uint32_t q = m; q > 1; q >>= 1)
    if (x[2] & q) t ^= q - 1;
  for (int i = 0; i < 3; ++i) x[i] ^= t;
  uint64_t key = 0;
  for (int b = kBits - 1; b >= 0; --b)
    for (int i = 0; i < 3; ++i) key = (key << 1) | ((x[i] >> b) & 1u);
  return key;
}

struct Quantizer {
  double lo[3], scale[3];
  uint32_t operator()(double v, int k) const {
    const double q = (v - lo[k]) * scale[k];
    return uint32_t(std::clamp(q, 0.0, double((1u << kBits) - 1)));
  }
};

// A stable permutation sorting `keys` (ties by index).
std::vector<uint32_t> SortedOrder(const std::vector<uint64_t>& keys) {
  std::vector<std::pair<uint64_t, uint32_t>> kv(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) kv[i] = {keys[i], uint32_t(i)};
  tbb::parallel_sort(kv.begin(), kv.end());
  std::vector<uint32_t> order(keys.size());
  for (size_t i = 0; i < kv.size(); ++i) order[i] = kv[i].second;
  return order;
}

}  // namespace

uint64_t HilbertKey(uint32_t x, uint32_t y, uint32_t z) {
  uint32_t a[3] = {x, y, z};
  return HilbertFromAxes(a);
}

void ReorderAlongHilbertCurve(TetMesh& mesh) {
  const uint32_t nv = mesh.num_vertices(), nt = mesh.num_tets();
  if (nv == 0) return;
  Quantizer quant;
  for (int k = 0; k < 3; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (uint32_t v = 0; v < nv; ++v) {
      lo = std::min(lo, mesh.positions[3 * size_t(v) + k]);
      hi = std::max(hi, mesh.positions[3 * size_t(v) + k]);
    }
    quant.lo[k] = lo;
    quant.scale[k] = hi > lo ? double((1u << kBits) - 1) / (hi - lo) : 0.0;
  }

  // Vertices.
  std::vector<uint64_t> keys(nv);
  ParallelFor<uint32_t>(0, nv, 4096, [&](uint32_t v) {
    const double* p = mesh.position(v);
    keys[v] = HilbertKey(quant(p[0], 0), quant(p[1], 1), quant(p[2], 2));
  });
  const std::vector<uint32_t> vorder = SortedOrder(keys);
  std::vector<uint32_t> vnew(nv);
  for (uint32_t i = 0; i < nv; ++i) vnew[vorder[i]] = i;
  std::vector<double> positions(mesh.positions.size());
  for (uint32_t i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k)
      positions[3 * size_t(i) + k] = mesh.positions[3 * size_t(vorder[i]) + k];
  mesh.positions = std::move(positions);
  for (ScalarField& f : mesh.fields) {
    std::vector<float> values(nv);
    for (uint32_t i = 0; i < nv; ++i) values[i] = f.values[vorder[i]];
    f.values = std::move(values);
  }
  for (uint32_t& v : mesh.tet_vertex) v = vnew[v];
  for (DegenerateCell& d : mesh.degenerate_cells)
    for (uint32_t& v : d.vertex) v = vnew[v];

  // Cells, by centroid.
  keys.assign(nt, 0);
  ParallelFor<uint32_t>(0, nt, 4096, [&](uint32_t t) {
    const uint32_t* c = mesh.tet(t);
    uint32_t q[3];
    for (int k = 0; k < 3; ++k) {
      const double s = mesh.position(c[0])[k] + mesh.position(c[1])[k] + mesh.position(c[2])[k] +
                       mesh.position(c[3])[k];
      q[k] = quant(0.25 * s, k);
    }
    keys[t] = HilbertKey(q[0], q[1], q[2]);
  });
  const std::vector<uint32_t> torder = SortedOrder(keys);
  std::vector<uint32_t> tet_vertex(mesh.tet_vertex.size()), tet_input(nt);
  for (uint32_t i = 0; i < nt; ++i) {
    std::copy_n(&mesh.tet_vertex[4 * size_t(torder[i])], 4, &tet_vertex[4 * size_t(i)]);
    tet_input[i] = mesh.tet_input[torder[i]];
  }
  mesh.tet_vertex = std::move(tet_vertex);
  mesh.tet_input = std::move(tet_input);
  if (!mesh.tet_cell.empty()) {
    std::vector<uint32_t> tet_cell(nt);
    for (uint32_t i = 0; i < nt; ++i) tet_cell[i] = mesh.tet_cell[torder[i]];
    mesh.tet_cell = std::move(tet_cell);
  }
}

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/topological_order.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <memory>
#include <queue>

#include "engine/util/check.h"

namespace xmpvo {

ArcRows MakeArcRows(uint32_t num_cells, std::vector<std::pair<uint32_t, uint32_t>> arcs) {
  // Mark the cells with arcs, rank the marks, then a counting sort by rank; each (short)
  // row is then sorted and deduplicated.
  ArcRows rows;
  if (arcs.empty()) return rows;
  const size_t words = (size_t(num_cells) + 63) / 64;
  rows.has.assign(words, 0);
  for (const auto& a : arcs) rows.has[a.first >> 6] |= uint64_t(1) << (a.first & 63);
  rows.rank.resize(words);
  uint32_t marked = 0;
  for (size_t w = 0; w < words; ++w) {
    rows.rank[w] = marked;
    marked += uint32_t(std::popcount(rows.has[w]));
  }
  rows.start.assign(size_t(marked) + 1, 0);
  for (const auto& a : arcs) ++rows.start[rows.Rank(a.first) + 1];
  for (uint32_t r = 0; r < marked; ++r) rows.start[r + 1] += rows.start[r];
  std::vector<uint32_t> fill(rows.start.begin(), rows.start.end() - 1);
  rows.after.resize(arcs.size());
  for (const auto& a : arcs) rows.after[fill[rows.Rank(a.first)]++] = a.second;
  uint32_t out = 0, row_begin = 0;
  for (uint32_t r = 0; r < marked; ++r) {
    const uint32_t lo = row_begin, hi = rows.start[r + 1];
    row_begin = hi;
    rows.start[r] = out;
    if (hi - lo > 1) std::sort(rows.after.begin() + lo, rows.after.begin() + hi);
    for (uint32_t i = lo; i < hi; ++i)
      if (i == lo || rows.after[i] != rows.after[i - 1]) rows.after[out++] = rows.after[i];
  }
  rows.start[marked] = out;
  rows.after.resize(out);
  return rows;
}

namespace {

// Calls f(next) for every cell that must come after c.
template <class F>
inline void ForEachAfter(const Topology& topo, const std::vector<uint8_t>& masks,
                         const ArcRows& extra, uint32_t c, const F& f) {
  const uint32_t* neighbor = &topo.tet_neighbor[4 * size_t(c)];
  for (uint32_t front = masks[c] >> 4; front; front &= front - 1)
    f(neighbor[std::countr_zero(front)]);
  extra.ForEach(c, f);
}

// Strongly connected components of the cells with left[c] set (iterative Tarjan). Returns
// them in topological order of the condensation (a component before those after it).
std::vector<std::vector<uint32_t>> Components(const Topology& topo,
                                              const std::vector<uint8_t>& masks,
                                              const ArcRows& extra,
                                              const std::vector<uint8_t>& left) {
  const uint32_t n = uint32_t(masks.size());
  std::vector<uint32_t> index(n, kNoCell), low(n, 0);
  std::vector<uint8_t> on_stack(n, 0);
  std::vector<uint32_t> stack;
  std::vector<std::vector<uint32_t>> comps;
  uint32_t counter = 0;
  struct Frame {
    uint32_t cell;
    std::vector<uint32_t> next;
    size_t i = 0;
  };
  std::vector<Frame> call;
  for (uint32_t root = 0; root < n; ++root) {
    if (!left[root] || index[root] != kNoCell) continue;
    auto push = [&](uint32_t c) {
      index[c] = low[c] = counter++;
      stack.push_back(c);
      on_stack[c] = 1;
      Frame fr{c, {}, 0};
      ForEachAfter(topo, masks, extra, c, [&](uint32_t s) {
        if (left[s]) fr.next.push_back(s);
      });
      call.push_back(std::move(fr));
    };
    push(root);
    while (!call.empty()) {
      Frame& fr = call.back();
      if (fr.i < fr.next.size()) {
        const uint32_t s = fr.next[fr.i++];
        if (index[s] == kNoCell)
          push(s);
        else if (on_stack[s])
          low[fr.cell] = std::min(low[fr.cell], index[s]);
        continue;
      }
      const uint32_t c = fr.cell;
      if (low[c] == index[c]) {
        std::vector<uint32_t> comp;
        uint32_t x;
        do {
          x = stack.back();
          stack.pop_back();
          on_stack[x] = 0;
          comp.push_back(x);
        } while (x != c);
        comps.push_back(std::move(comp));
      }
      call.pop_back();
      if (!call.empty()) low[call.back().cell] = std::min(low[call.back().cell], low[c]);
    }
  }
  std::reverse(comps.begin(), comps.end());  // Tarjan emits sinks first
  return comps;
}

// A concrete cycle inside component `comp` (BFS from its first cell back to itself).
std::vector<uint32_t> FindCycle(const Topology& topo, const std::vector<uint8_t>& masks,
                                const ArcRows& extra, const std::vector<uint32_t>& comp) {
  std::vector<uint32_t> sorted(comp);
  std::sort(sorted.begin(), sorted.end());
  auto in_comp = [&](uint32_t c) { return std::binary_search(sorted.begin(), sorted.end(), c); };
  const uint32_t start = sorted.front();
  std::vector<std::pair<uint32_t, uint32_t>> parent;  // (cell, predecessor), sorted on insert
  std::vector<uint32_t> frontier{start}, seen{start};
  std::vector<uint32_t> pred_of(sorted.size(), kNoCell);
  auto slot = [&](uint32_t c) {
    return size_t(std::lower_bound(sorted.begin(), sorted.end(), c) - sorted.begin());
  };
  for (size_t head = 0; head < frontier.size(); ++head) {
    const uint32_t c = frontier[head];
    bool closed = false;
    ForEachAfter(topo, masks, extra, c, [&](uint32_t s) {
      if (closed || !in_comp(s)) return;
      if (s == start) {
        pred_of[slot(start)] = c;
        closed = true;
      } else if (pred_of[slot(s)] == kNoCell) {
        pred_of[slot(s)] = c;
        frontier.push_back(s);
      }
    });
    if (closed) break;
  }
  std::vector<uint32_t> cycle;
  uint32_t c = pred_of[slot(start)];
  XMPVO_CHECK(c != kNoCell);
  while (c != start) {
    cycle.push_back(c);
    c = pred_of[slot(c)];
  }
  cycle.push_back(start);
  std::reverse(cycle.begin(), cycle.end());  // start, then each cell after the previous
  return cycle;
}

// The LIFO stack of ready cells: a buffer for every cell (each is pushed at most once),
// uninitialised, so that Drain keeps its top in a register.
struct ReadyStack {
  explicit ReadyStack(size_t cells) : cell(new uint32_t[cells > 0 ? cells : 1]) {}
  std::unique_ptr<uint32_t[]> cell;
  size_t size = 0;
  void Push(uint32_t c) { cell[size++] = c; }
};

// Emits cells from `ready`, the last made ready first, until none is left. The walk is
// bound by reading each emitted cell's row of neighbours (a large array it jumps across),
// and the last cell made ready is the next one out, so fetching a row only then comes too
// late: the row (and mask) of every cell an arc reaches is fetched as soon as the arc is
// counted, however many arcs into it are left (a cell with several arcs in has its row on
// the way from the first one), and a row is fetched again when its cell goes under the
// stack's top (docs/design-notes.md). Prefetches change no order. The arrays are read
// through local pointers and the stack's top is a local: a byte store (the in-degree) may
// alias anything, so through the vectors every array's address and the stack's end were
// loaded again after each decrement.
template <class Count>
void Drain(const Topology& topo, const std::vector<uint8_t>& masks, const ArcRows& extra,
           std::vector<Count>& indeg_vector, ReadyStack& ready, std::vector<uint32_t>& order) {
  const uint32_t* const neighbors = topo.tet_neighbor.data();
  const uint8_t* const mask = masks.data();
  Count* const indeg = indeg_vector.data();
  uint32_t* const stack = ready.cell.get();
  size_t top = ready.size;
  auto reach = [&](uint32_t s) {
    if (--indeg[s] == 0) stack[top++] = s;
    __builtin_prefetch(&neighbors[4 * size_t(s)]);
    __builtin_prefetch(&mask[s]);
  };
  while (top > 0) {
    const uint32_t c = stack[--top];
    // The cell below comes out after c's run: start fetching its row now.
    if (top > 0) __builtin_prefetch(&neighbors[4 * size_t(stack[top - 1])]);
    order.push_back(c);
    const uint32_t* neighbor = &neighbors[4 * size_t(c)];
    for (uint32_t front = mask[c] >> 4; front; front &= front - 1)
      reach(neighbor[std::countr_zero(front)]);
    extra.ForEach(c, reach);
  }
  ready.size = 0;
}

// Bit c set when indeg[c] == 0, for every cell: a snapshot, as the walk changes indeg.
std::vector<uint64_t> ZeroBits(const std::vector<uint8_t>& indeg) {
  const size_t n = indeg.size();
  std::vector<uint64_t> bits((n + 63) / 64, 0);
  const uint8_t* d = indeg.data();
  constexpr uint64_t k7F = 0x7F7F7F7F7F7F7F7Full;
  size_t c = 0;
  for (; c + 8 <= n; c += 8) {
    uint64_t x;
    std::memcpy(&x, d + c, 8);
    // The high bit of each zero byte (exact: no carries across bytes), then those eight
    // bits packed into one byte, cell c + i at bit i.
    const uint64_t zero = ~(((x & k7F) + k7F) | x | k7F);
    bits[c >> 6] |= (((zero >> 7) * 0x0102040810204080ull) >> 56) << (c & 63);
  }
  for (; c < n; ++c) bits[c >> 6] |= uint64_t(d[c] == 0) << (c & 63);
  return bits;
}
std::vector<uint64_t> ZeroBits(const std::vector<uint32_t>& indeg) {
  std::vector<uint64_t> bits((indeg.size() + 63) / 64, 0);
  for (size_t c = 0; c < indeg.size(); ++c) bits[c >> 6] |= uint64_t(indeg[c] == 0) << (c & 63);
  return bits;
}

// True when some cell of the 64 in word w of a bitmap has a face arc out (a front-face bit).
// False for a word past the end or short (the caller's loop takes those cell by cell).
inline bool FrontArcsInWord(const std::vector<uint8_t>& masks, size_t w) {
  if ((w + 1) * 64 > masks.size()) return true;
  uint64_t any = 0;
  for (int k = 0; k < 8; ++k) {
    uint64_t x;
    std::memcpy(&x, masks.data() + w * 64 + 8 * k, 8);
    any |= x;
  }
  return (any & 0xF0F0F0F0F0F0F0F0ull) != 0;
}

// Kahn's traversal with in-degrees of type Count. Cells on or after a cycle are never
// reached: their in-degrees stay above zero.
template <class Count>
void Kahn(const Topology& topo, const std::vector<uint8_t>& masks, const ArcRows& extra,
          const std::vector<float>* depth, std::vector<Count>& indeg,
          std::vector<uint32_t>& order) {
  const uint32_t n = uint32_t(masks.size());
  if (depth) {
    // Farthest ready cell first; ties by index.
    auto farther_last = [&](uint32_t a, uint32_t b) {
      return (*depth)[a] != (*depth)[b] ? (*depth)[a] < (*depth)[b] : a > b;
    };
    std::priority_queue<uint32_t, std::vector<uint32_t>, decltype(farther_last)> ready(
        farther_last);
    for (uint32_t c = 0; c < n; ++c)
      if (indeg[c] == 0) ready.push(c);
    while (!ready.empty()) {
      const uint32_t c = ready.top();
      ready.pop();
      order.push_back(c);
      ForEachAfter(topo, masks, extra, c, [&](uint32_t s) {
        if (--indeg[s] == 0) ready.push(s);
      });
    }
  } else {
    // The cells ready at the start come out in increasing index order, each followed by
    // what it makes ready (Drain): the sequence of one LIFO stack that holds them, the
    // smallest on top, under the cells made ready later. Most of them have no arcs out
    // (on a path through a mesh, every cell outside the frustum): those go straight to
    // the order, without passing through the stack or prefetching a row, which was most
    // of the walk's work (docs/design-notes.md). Same order as the stack.
    const std::vector<uint64_t> start = ZeroBits(indeg);
    ReadyStack ready(n);
    for (size_t w = 0; w < start.size(); ++w) {
      // A whole word of start cells without arcs out (runs of cells outside the frustum):
      // their 64 indices in one step, the same sequence.
      if (start[w] == ~uint64_t(0) && (extra.has.empty() || extra.has[w] == 0) &&
          !FrontArcsInWord(masks, w)) {
        const size_t at = order.size();
        order.resize(at + 64);
        for (uint32_t i = 0; i < 64; ++i) order[at + i] = uint32_t(w * 64) + i;
        continue;
      }
      for (uint64_t bits = start[w]; bits; bits &= bits - 1) {
        const uint32_t c = uint32_t(w * 64 + std::countr_zero(bits));
        if ((masks[c] >> 4) == 0 && !extra.Has(c)) {
          order.push_back(c);
          continue;
        }
        ready.Push(c);
        Drain(topo, masks, extra, indeg, ready, order);
      }
    }
  }
}

// The cells Kahn's traversal never reached (in-degree left above 0) lie on or after a
// cycle: emit them component by component (see TopologicalOrder in the header).
template <class Count>
void EmitCycles(const Topology& topo, const std::vector<uint8_t>& masks, const ArcRows& extra,
                const std::vector<Count>& indeg,
                const std::function<std::vector<float>()>& depth_for_cycles, SortResult& result) {
  std::vector<uint32_t>& order = result.order;
  if (order.size() == masks.size()) return;
  std::vector<uint8_t> left(masks.size(), 0);
  for (size_t c = 0; c < masks.size(); ++c) left[c] = indeg[c] > 0;
  std::vector<std::vector<uint32_t>> comps = Components(topo, masks, extra, left);
  const std::vector<float> dist = depth_for_cycles();
  for (std::vector<uint32_t>& comp : comps) {
    if (comp.size() > 1) {
      ++result.stats.cycles;
      result.stats.cycle_cells += uint32_t(comp.size());
      if (result.stats.cycle_example.empty())
        result.stats.cycle_example = FindCycle(topo, masks, extra, comp);
    }
    std::sort(comp.begin(), comp.end(), [&](uint32_t a, uint32_t b) {
      return dist[a] != dist[b] ? dist[a] > dist[b] : a < b;
    });
    order.insert(order.end(), comp.begin(), comp.end());
  }
  XMPVO_CHECK_EQ(order.size(), masks.size());
}

// Bits set in the low nibble: the face arcs into a cell (a table: std::popcount is a
// library call without -mpopcnt).
constexpr uint8_t kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

// indeg[c] = the face arcs into c, for every cell. Eight cells per step (bit counts within
// each byte of a word): the loop runs over every cell of every sort, and the table lookup
// above does not vectorize at -O2.
void FaceArcsIn(const std::vector<uint8_t>& masks, std::vector<uint8_t>& indeg) {
  const size_t n = masks.size();
  indeg.resize(n);
  const uint8_t* m = masks.data();
  uint8_t* d = indeg.data();
  constexpr uint64_t kLow = 0x0F0F0F0F0F0F0F0Full, k5 = 0x0505050505050505ull,
                     k3 = 0x0303030303030303ull;
  size_t c = 0;
  for (; c + 8 <= n; c += 8) {
    uint64_t x;
    std::memcpy(&x, m + c, 8);
    x &= kLow;
    x -= (x >> 1) & k5;               // per bit pair: its count
    x = (x & k3) + ((x >> 2) & k3);   // per nibble: its count (<= 4, no carry out)
    std::memcpy(d + c, &x, 8);
  }
  for (; c < n; ++c) d[c] = kBits[m[c] & 0xF];
}

}  // namespace

void TopologicalOrder(const Topology& topo, const std::vector<uint8_t>& masks, const ArcRows& extra,
                      const std::vector<float>* depth,
                      const std::function<std::vector<float>()>& depth_for_cycles,
                      SortResult& result) {
  const uint32_t n = uint32_t(masks.size());
  std::vector<uint32_t>& order = result.order;
  order.clear();
  order.reserve(n);
  // One byte per in-degree keeps the counters in cache (4 face arcs plus a few boundary
  // arcs); a cell with 255 or more falls back to 32-bit counters.
  std::vector<uint8_t> indeg8;
  FaceArcsIn(masks, indeg8);
  bool small = true;
  for (uint32_t a : extra.after) {
    if (indeg8[a] == 255) {
      small = false;
      break;
    }
    ++indeg8[a];
  }
  if (small) {
    Kahn(topo, masks, extra, depth, indeg8, order);
    EmitCycles(topo, masks, extra, indeg8, depth_for_cycles, result);
  } else {
    std::vector<uint32_t> indeg(n);
    for (uint32_t c = 0; c < n; ++c) indeg[c] = kBits[masks[c] & 0xF];
    for (uint32_t a : extra.after) ++indeg[a];
    Kahn(topo, masks, extra, depth, indeg, order);
    EmitCycles(topo, masks, extra, indeg, depth_for_cycles, result);
  }
}

void GatedTraversal::Begin(const Topology& topo, const std::vector<uint8_t>& masks,
                           const std::vector<uint32_t>& gated, std::vector<uint32_t>& order) {
  const uint32_t n = uint32_t(masks.size());
  FaceArcsIn(masks, indeg_);
  gated_ = gated;
  for (uint32_t c : gated_) indeg_[c] = uint8_t(indeg_[c] + 1);  // <= 5
  order.clear();
  order.reserve(n);
  const ArcRows none;
  Kahn(topo, masks, none, nullptr, indeg_, order);
}

void GatedTraversal::Finish(const Topology& topo, const std::vector<uint8_t>& masks,
                            const ArcRows& extra,
                            const std::function<std::vector<float>()>& depth_for_cycles,
                            SortResult& result) {
  std::vector<uint32_t>& order = result.order;
  // After Begin, a cell was emitted exactly when its counter is 0 (the ready stack ran
  // dry), and every target of an extra arc is gated (counter >= 1). An arc from an
  // emitted cell is already satisfied; the others count. 32-bit counters when a byte
  // would overflow.
  auto emitted = [&](uint32_t c) { return indeg_[c] == 0; };
  std::vector<uint32_t> add;  // targets to count, in row order
  for (size_t w = 0; w < extra.has.size(); ++w)
    for (uint64_t bits = extra.has[w]; bits; bits &= bits - 1) {
      const uint32_t c = uint32_t(w * 64 + std::countr_zero(bits));
      if (!emitted(c)) extra.ForEach(c, [&](uint32_t b) { add.push_back(b); });
    }
  size_t counted = 0;
  for (; counted < add.size() && indeg_[add[counted]] < 255; ++counted) {
    XMPVO_CHECK(!emitted(add[counted]));
    ++indeg_[add[counted]];
  }
  auto run = [&](auto& indeg) {
    // Release the gates; the rest of the traversal sees every arc.
    ReadyStack ready(masks.size());
    for (size_t k = gated_.size(); k-- > 0;)
      if (--indeg[gated_[k]] == 0) ready.Push(gated_[k]);
    Drain(topo, masks, extra, indeg, ready, order);
    EmitCycles(topo, masks, extra, indeg, depth_for_cycles, result);
  };
  if (counted == add.size()) {
    run(indeg_);
  } else {
    std::vector<uint32_t> indeg(indeg_.begin(), indeg_.end());
    for (; counted < add.size(); ++counted) ++indeg[add[counted]];
    run(indeg);
  }
  indeg_.clear();
  gated_.clear();
}

}  // namespace xmpvo

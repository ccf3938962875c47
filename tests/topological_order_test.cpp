// SPDX-License-Identifier: Apache-2.0
// TopologicalOrder on hand-made relations (extra arcs only, cells without neighbours, and
// MPVO masks across one shared face): chains, a diamond, duplicate arcs, the MPVONC depth
// rule, and a cycle with a head and a tail. GatedTraversal on strips of cells chained
// across faces: where its first phase stops, arcs from cells it emitted, cycles, wide
// counters.
#include "engine/sort/topological_order.h"

#include <algorithm>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "engine/mesh/tet_mesh.h"

namespace xmpvo {
namespace {

using Arcs = std::vector<std::pair<uint32_t, uint32_t>>;

Topology Isolated(uint32_t n) {
  Topology t;
  t.tet_neighbor.assign(4 * size_t(n), kNoCell);
  return t;
}

struct Sorted {
  SortResult result;
  int depth_calls = 0;
};

// Sorts n isolated cells under `arcs`; `cycle_depth` is what the cycle rule measures.
Sorted Order(uint32_t n, const Arcs& arcs, const std::vector<float>* depth = nullptr,
             std::vector<float> cycle_depth = {}) {
  const Topology topo = Isolated(n);
  const std::vector<uint8_t> masks(n, 0);
  const ArcRows rows = MakeArcRows(n, arcs);
  if (cycle_depth.empty()) cycle_depth.assign(n, 0.0f);
  Sorted run;
  TopologicalOrder(
      topo, masks, rows, depth,
      [&] {
        ++run.depth_calls;
        return cycle_depth;
      },
      run.result);
  return run;
}

std::vector<uint32_t> Rank(const std::vector<uint32_t>& order, uint32_t n) {
  std::vector<uint32_t> r(n, kNoCell);
  for (uint32_t i = 0; i < order.size(); ++i) r[order[i]] = i;
  return r;
}

void ExpectComplete(const std::vector<uint32_t>& order, uint32_t n) {
  ASSERT_EQ(order.size(), n);
  EXPECT_EQ(std::set<uint32_t>(order.begin(), order.end()).size(), n);
  for (uint32_t c : order) EXPECT_LT(c, n);
}

void ExpectRespects(const std::vector<uint32_t>& order, uint32_t n, const Arcs& arcs) {
  const std::vector<uint32_t> r = Rank(order, n);
  for (const auto& [a, b] : arcs) EXPECT_LT(r[a], r[b]) << a << " must precede " << b;
}

TEST(MakeArcRows, SortsAndDeduplicates) {
  const ArcRows rows = MakeArcRows(4, {{2, 1}, {0, 3}, {2, 1}, {0, 1}, {0, 3}, {3, 2}});
  EXPECT_EQ(rows.size(), 4u);
  auto row = [&](uint32_t c) {
    std::vector<uint32_t> out;
    rows.ForEach(c, [&](uint32_t s) { out.push_back(s); });
    return out;
  };
  EXPECT_EQ(row(0), (std::vector<uint32_t>{1, 3}));
  EXPECT_TRUE(row(1).empty());
  EXPECT_FALSE(rows.Has(1));
  EXPECT_EQ(row(2), (std::vector<uint32_t>{1}));
  EXPECT_EQ(row(3), (std::vector<uint32_t>{2}));
  const ArcRows empty = MakeArcRows(3, {});
  EXPECT_EQ(empty.size(), 0u);
  for (uint32_t c = 0; c < 3; ++c) EXPECT_FALSE(empty.Has(c));
}

// Rows of cells spread over several 64-bit words keep their ranks straight.
TEST(MakeArcRows, RanksAcrossWords) {
  std::vector<std::pair<uint32_t, uint32_t>> arcs;
  for (uint32_t c = 0; c < 1000; c += 7) arcs.push_back({c, 999 - c}), arcs.push_back({c, c});
  const ArcRows rows = MakeArcRows(1000, arcs);
  for (uint32_t c = 0; c < 1000; ++c) {
    std::vector<uint32_t> got;
    rows.ForEach(c, [&](uint32_t s) { got.push_back(s); });
    if (c % 7) {
      EXPECT_TRUE(got.empty()) << c;
    } else {
      std::vector<uint32_t> want = {std::min(c, 999 - c), std::max(c, 999 - c)};
      want.erase(std::unique(want.begin(), want.end()), want.end());
      EXPECT_EQ(got, want) << c;
    }
  }
}

TEST(TopologicalOrder, Chain) {
  const Arcs arcs = {{3, 1}, {1, 0}, {0, 4}, {4, 2}};
  const Sorted run = Order(5, arcs);
  EXPECT_EQ(run.result.order, (std::vector<uint32_t>{3, 1, 0, 4, 2}));
  EXPECT_EQ(run.result.stats.cycles, 0u);
  EXPECT_EQ(run.result.stats.cycle_cells, 0u);
  EXPECT_TRUE(run.result.stats.cycle_example.empty());
  EXPECT_EQ(run.depth_calls, 0) << "the cycle rule's distances are needed only for a cycle";
}

TEST(TopologicalOrder, Diamond) {
  const Arcs arcs = {{2, 0}, {2, 3}, {0, 1}, {3, 1}};
  const Sorted run = Order(4, arcs);
  ExpectComplete(run.result.order, 4);
  ExpectRespects(run.result.order, 4, arcs);
  EXPECT_EQ(run.result.order.front(), 2u);
  EXPECT_EQ(run.result.order.back(), 1u);
  EXPECT_EQ(run.result.stats.cycles, 0u);
}

TEST(TopologicalOrder, DuplicateArcs) {
  const Arcs arcs = {{0, 1}, {0, 1}, {1, 2}, {0, 1}, {1, 2}, {0, 2}, {0, 2}};
  const Sorted run = Order(3, arcs);
  EXPECT_EQ(run.result.order, (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(run.result.stats.cycles, 0u);
}

TEST(TopologicalOrder, UnrelatedCellsAllEmitted) {
  const Sorted run = Order(6, {});
  ExpectComplete(run.result.order, 6);
  EXPECT_EQ(run.depth_calls, 0);
}

// The documented sequence, whatever shortcuts the traversal takes: the cells ready at the
// start in increasing index order, each followed by what it makes ready, last made ready
// first (one LIFO stack, the smallest start cell on top). Over several 64-cell words: whole
// words without arcs (appended in one step), words with arcs out or in, a short last word.
TEST(TopologicalOrder, StartCellsInIndexOrderAcrossWholeWords) {
  // Words 0 and 2 have no arcs; 1, 3, 4 and 5 have arcs out or in; 6 is short.
  const uint32_t n = 64 * 6 + 7;
  const Arcs arcs = {{70, 66}, {66, 250}, {70, 200}, {300, 320}, {320, 260}, {390, 9 + 64 * 5}};
  const Sorted run = Order(n, arcs);
  ExpectComplete(run.result.order, n);
  const ArcRows rows = MakeArcRows(n, arcs);
  std::vector<uint32_t> indeg(n, 0);
  for (const auto& a : arcs) ++indeg[a.second];
  std::vector<uint32_t> stack, expected;
  for (uint32_t c = n; c-- > 0;)
    if (indeg[c] == 0) stack.push_back(c);
  while (!stack.empty()) {
    const uint32_t c = stack.back();
    stack.pop_back();
    expected.push_back(c);
    rows.ForEach(c, [&](uint32_t s) {
      if (--indeg[s] == 0) stack.push_back(s);
    });
  }
  EXPECT_EQ(run.result.order, expected);
}

TEST(TopologicalOrder, DepthPicksTheFarthestReadyCell) {
  // MPVONC: among ready cells the largest depth goes first.
  const std::vector<float> depth = {1, 5, 3, 4, 2};
  const Sorted free = Order(5, {}, &depth);
  EXPECT_EQ(free.result.order, (std::vector<uint32_t>{1, 3, 2, 4, 0}));
  // Arcs still win over depth: 0 before 1.
  const Sorted tied = Order(5, {{0, 1}}, &depth);
  EXPECT_EQ(tied.result.order, (std::vector<uint32_t>{3, 2, 4, 0, 1}));
}

TEST(TopologicalOrder, CycleWithHeadAndTail) {
  // 5 -> 0 -> 1 -> 2 -> 0 (the cycle), 2 -> 3 -> 4 (the tail), 6 unrelated.
  const Arcs arcs = {{5, 0}, {0, 1}, {1, 2}, {2, 0}, {2, 3}, {3, 4}};
  const std::vector<float> dist = {1, 3, 2, 0,
                                   0, 0, 0};  // the cycle by decreasing distance: 1, 2, 0
  const Sorted run = Order(7, arcs, nullptr, dist);
  const SortStats& s = run.result.stats;
  ExpectComplete(run.result.order, 7);
  EXPECT_EQ(s.cycles, 1u);
  EXPECT_EQ(s.cycle_cells, 3u);
  EXPECT_EQ(run.depth_calls, 1);
  ASSERT_EQ(s.cycle_example.size(), 3u);
  EXPECT_EQ(std::set<uint32_t>(s.cycle_example.begin(), s.cycle_example.end()),
            (std::set<uint32_t>{0, 1, 2}));
  const std::set<std::pair<uint32_t, uint32_t>> rel(arcs.begin(), arcs.end());
  for (size_t i = 0; i < 3; ++i)
    EXPECT_TRUE(rel.count({s.cycle_example[i], s.cycle_example[(i + 1) % 3]}))
        << s.cycle_example[i] << " -> " << s.cycle_example[(i + 1) % 3] << " is not an arc";
  // Arcs outside the cycle are kept: the head before it, the tail after it in order.
  const std::vector<uint32_t> r = Rank(run.result.order, 7);
  for (uint32_t c : {0u, 1u, 2u}) {
    EXPECT_LT(r[5], r[c]);
    EXPECT_LT(r[c], r[3]);
  }
  EXPECT_LT(r[3], r[4]);
  // Inside the cycle, by decreasing distance.
  EXPECT_LT(r[1], r[2]);
  EXPECT_LT(r[2], r[0]);
}

TEST(TopologicalOrder, TwoCyclesAndASelfContainedTwoCycle) {
  // 0 <-> 1, and 2 -> 3 -> 4 -> 2 after it.
  const Arcs arcs = {{0, 1}, {1, 0}, {1, 2}, {2, 3}, {3, 4}, {4, 2}};
  const Sorted run = Order(5, arcs);
  const SortStats& s = run.result.stats;
  ExpectComplete(run.result.order, 5);
  EXPECT_EQ(s.cycles, 2u);
  EXPECT_EQ(s.cycle_cells, 5u);
  ASSERT_GE(s.cycle_example.size(), 2u);
  const std::set<std::pair<uint32_t, uint32_t>> rel(arcs.begin(), arcs.end());
  for (size_t i = 0; i < s.cycle_example.size(); ++i)
    EXPECT_TRUE(rel.count({s.cycle_example[i], s.cycle_example[(i + 1) % s.cycle_example.size()]}));
  const std::vector<uint32_t> r = Rank(run.result.order, 5);
  for (uint32_t a : {0u, 1u})
    for (uint32_t b : {2u, 3u, 4u}) EXPECT_LT(r[a], r[b]) << "components in topological order";
}

// A chain of n cells across faces, the face slots rotating along it (out through slot
// c % 4, in through (c + 2) % 4), forward or backward: the in-degrees counted from the
// masks (eight cells at a time, then the tail) must give exactly the chain, for lengths
// on both sides of the eight-cell step, with and without gates.
TEST(TopologicalOrder, ChainsThroughEveryFaceSlotAndLength) {
  for (uint32_t n = 1; n <= 21; ++n)
    for (bool forward : {true, false}) {
      Topology topo = Isolated(n);
      std::vector<uint8_t> masks(n, 0);
      std::vector<uint32_t> want(n);
      for (uint32_t k = 0; k < n; ++k) want[k] = forward ? k : n - 1 - k;
      for (uint32_t k = 0; k + 1 < n; ++k) {
        const uint32_t a = want[k], b = want[k + 1];  // a before b
        const uint32_t out = a % 4, in = (b + 2) % 4;
        topo.tet_neighbor[4 * a + out] = b;
        topo.tet_neighbor[4 * b + in] = a;
        masks[a] |= uint8_t(1u << (4 + out));
        masks[b] |= uint8_t(1u << in);
      }
      SortResult plain;
      TopologicalOrder(
          topo, masks, ArcRows{}, nullptr, [n] { return std::vector<float>(n, 0.0f); }, plain);
      EXPECT_EQ(plain.order, want) << n << (forward ? " forward" : " backward");
      EXPECT_EQ(plain.stats.cycles, 0u);
      SortResult gated;
      GatedTraversal traversal;
      traversal.Begin(topo, masks, {want[n / 2]}, gated.order);
      EXPECT_EQ(gated.order.size(), n / 2) << n;
      traversal.Finish(topo, masks, ArcRows{}, [n] { return std::vector<float>(n, 0.0f); },
                       gated);
      EXPECT_EQ(gated.order, want) << n << (forward ? " forward" : " backward");
    }
}

TEST(TopologicalOrder, MasksAcrossASharedFace) {
  // Cells 0 and 1 share face 2 of cell 0 and face 0 of cell 1; the masks say 1 is in front
  // of 0 (0 first). An extra arc 2 -> 1 and the face order must both hold.
  Topology topo = Isolated(3);
  topo.tet_neighbor[4 * 0 + 2] = 1;
  topo.tet_neighbor[4 * 1 + 0] = 0;
  std::vector<uint8_t> masks(3, 0);
  masks[0] = uint8_t(1u << (4 + 2));  // neighbour across face 2 comes after
  masks[1] = uint8_t(1u << 0);        // neighbour across face 0 comes before
  for (const Arcs& extra : {Arcs{}, Arcs{{2, 1}}, Arcs{{1, 2}}}) {
    SortResult result;
    TopologicalOrder(
        topo, masks, MakeArcRows(3, extra), nullptr, [] { return std::vector<float>(3, 0.0f); },
        result);
    ExpectComplete(result.order, 3);
    Arcs all = extra;
    all.push_back({0, 1});
    ExpectRespects(result.order, 3, all);
    EXPECT_EQ(result.stats.cycles, 0u);
  }
  // Reversed masks plus an extra arc 0 -> 1 make a 2-cycle.
  masks[0] = uint8_t(1u << 2);
  masks[1] = uint8_t(1u << (4 + 0));
  SortResult result;
  TopologicalOrder(
      topo, masks, MakeArcRows(3, {{0, 1}}), nullptr, [] { return std::vector<float>(3, 0.0f); },
      result);
  ExpectComplete(result.order, 3);
  EXPECT_EQ(result.stats.cycles, 1u);
  EXPECT_EQ(result.stats.cycle_cells, 2u);
}

}  // namespace
}  // namespace xmpvo

namespace xmpvo {
namespace {

// More than 255 arcs into one cell take the 32-bit in-degree path; with and without a
// cycle behind it the result must be the same kind of order as on the byte path.
TEST(TopologicalOrder, ManyArcsIntoOneCell) {
  const uint32_t n = 600;
  Arcs arcs;
  for (uint32_t i = 1; i < n; ++i) arcs.push_back({i, 0});
  for (uint32_t i = 1; i + 1 < n; ++i) arcs.push_back({i, i + 1});
  Sorted run = Order(n, arcs);
  ExpectComplete(run.result.order, n);
  ExpectRespects(run.result.order, n, arcs);
  EXPECT_EQ(run.result.order.back(), 0u);
  EXPECT_EQ(run.result.stats.cycles, 0u);
  arcs.push_back({0, 1});  // closes a cycle through every cell
  run = Order(n, arcs);
  ExpectComplete(run.result.order, n);
  EXPECT_EQ(run.result.stats.cycles, 1u);
  EXPECT_EQ(run.result.stats.cycle_cells, n);
}

}  // namespace
}  // namespace xmpvo

namespace xmpvo {
namespace {

// Strips of cells, each a chain across faces: cell i's face 1 leads to i + 1 (in front,
// after it), face 0 back to i - 1. `starts` are the first cells of the strips.
struct Strips {
  Topology topo;
  std::vector<uint8_t> masks;
  Arcs face_arcs;
};
Strips MakeStrips(uint32_t n, const std::vector<uint32_t>& starts) {
  Strips s{Isolated(n), std::vector<uint8_t>(n, 0), {}};
  for (uint32_t i = 0; i + 1 < n; ++i) {
    if (std::find(starts.begin(), starts.end(), i + 1) != starts.end()) continue;
    s.topo.tet_neighbor[4 * i + 1] = i + 1;
    s.topo.tet_neighbor[4 * (i + 1) + 0] = i;
    s.masks[i] |= uint8_t(1u << (4 + 1));
    s.masks[i + 1] |= uint8_t(1u << 0);
    s.face_arcs.push_back({i, i + 1});
  }
  return s;
}

SortResult Gated(const Strips& s, const std::vector<uint32_t>& gated, const Arcs& extra,
                 size_t* first_phase = nullptr) {
  SortResult result;
  GatedTraversal traversal;
  traversal.Begin(s.topo, s.masks, gated, result.order);
  if (first_phase) *first_phase = result.order.size();
  const uint32_t n = uint32_t(s.masks.size());
  traversal.Finish(s.topo, s.masks, MakeArcRows(n, extra),
                   [n] { return std::vector<float>(n, 0.0f); }, result);
  return result;
}

TEST(GatedTraversal, FirstPhaseStopsAtTheGatesAndTheWholeOrderHolds) {
  // Strips 0..24 and 25..49; the gated 5 and 30 hold back the rest of each strip. The
  // sources of the extra arcs 12 -> 30 and 20 -> 30 (twice) wait behind the gate of 5.
  const Strips s = MakeStrips(50, {0, 25});
  const Arcs extra = {{12, 30}, {20, 30}, {20, 30}};
  size_t first = 0;
  const SortResult r = Gated(s, {5, 30}, extra, &first);
  EXPECT_EQ(first, 10u);  // 0..4 and 25..29
  ExpectComplete(r.order, 50);
  ExpectRespects(r.order, 50, extra);
  ExpectRespects(r.order, 50, s.face_arcs);
  EXPECT_EQ(r.stats.cycles, 0u);
}

TEST(GatedTraversal, ArcsFromCellsOfTheFirstPhaseAreAlreadyMet) {
  // 2 is emitted before the gate of 30 opens; its arc must not hold 30 back forever.
  const Strips s = MakeStrips(50, {0, 25});
  const Arcs extra = {{2, 30}, {27, 30}};
  const SortResult r = Gated(s, {30}, extra);
  ExpectComplete(r.order, 50);
  ExpectRespects(r.order, 50, extra);
  ExpectRespects(r.order, 50, s.face_arcs);
}

TEST(GatedTraversal, CycleThroughAnExtraArcIsReported) {
  // 45 -> 10 against the strip 0 -> ... -> 49.
  const Strips s = MakeStrips(50, {0});
  const SortResult r = Gated(s, {10}, {{45, 10}});
  ExpectComplete(r.order, 50);
  EXPECT_EQ(r.stats.cycles, 1u);
  EXPECT_EQ(r.stats.cycle_cells, 36u);  // 10..45
  EXPECT_FALSE(r.stats.cycle_example.empty());
}

TEST(GatedTraversal, ManyArcsIntoOneCellTakeWideCounters) {
  // Every cell gated (none emitted by the first phase); 599 arcs into cell 0 overflow a
  // byte counter.
  const uint32_t n = 600;
  std::vector<uint32_t> all(n);
  for (uint32_t i = 0; i < n; ++i) all[i] = i;
  Arcs extra;
  for (uint32_t i = 1; i < n; ++i) extra.push_back({i, 0});
  for (uint32_t i = 1; i + 1 < n; ++i) extra.push_back({i, i + 1});
  const Strips isolated{Isolated(n), std::vector<uint8_t>(n, 0), {}};
  size_t first = 1;
  SortResult r = Gated(isolated, all, extra, &first);
  EXPECT_EQ(first, 0u);
  ExpectComplete(r.order, n);
  ExpectRespects(r.order, n, extra);
  EXPECT_EQ(r.order.back(), 0u);
  extra.push_back({0, 1});
  r = Gated(isolated, all, extra);
  ExpectComplete(r.order, n);
  EXPECT_EQ(r.stats.cycles, 1u);
  EXPECT_EQ(r.stats.cycle_cells, n);
}

}  // namespace
}  // namespace xmpvo

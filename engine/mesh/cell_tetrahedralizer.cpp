// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/cell_tetrahedralizer.h"

#include <algorithm>
#include <string>
#include <unordered_set>
#include <vector>

namespace xmpvo {

namespace {

// Faces of a shape as local corner polygons (at most 6 corners each).
struct Face {
  int n;
  int v[6];
};
struct FaceList {
  int count = 0;
  Face face[8];
};

FaceList PrismFaces(int n) {
  FaceList f;
  Face bottom{n, {}}, top{n, {}};
  for (int i = 0; i < n; ++i) bottom.v[i] = i, top.v[i] = n + i;
  f.face[f.count++] = bottom;
  f.face[f.count++] = top;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    f.face[f.count++] = Face{4, {i, j, n + j, n + i}};
  }
  return f;
}

const FaceList& Faces(CellShape s) {
  static const FaceList kTet = {4,
                                {{3, {1, 2, 3}}, {3, {0, 3, 2}}, {3, {0, 1, 3}}, {3, {0, 2, 1}}}};
  static const FaceList kHex = {6,
                                {{4, {0, 3, 2, 1}},
                                 {4, {4, 5, 6, 7}},
                                 {4, {0, 1, 5, 4}},
                                 {4, {1, 2, 6, 5}},
                                 {4, {2, 3, 7, 6}},
                                 {4, {3, 0, 4, 7}}}};
  static const FaceList kWedge = PrismFaces(3);
  static const FaceList kPyramid = {
      5, {{4, {0, 3, 2, 1}}, {3, {0, 1, 4}}, {3, {1, 2, 4}}, {3, {2, 3, 4}}, {3, {3, 0, 4}}}};
  static const FaceList kPenta = PrismFaces(5);
  static const FaceList kHexa = PrismFaces(6);
  switch (s) {
    case CellShape::kHex:
      return kHex;
    case CellShape::kWedge:
      return kWedge;
    case CellShape::kPyramid:
      return kPyramid;
    case CellShape::kPentaPrism:
      return kPenta;
    case CellShape::kHexaPrism:
      return kHexa;
    default:
      return kTet;
  }
}

// A face's global ids with cyclically repeated ones merged (a collapsed edge).
int FaceIds(const Face& f, const uint32_t* corners, uint32_t* ids) {
  int n = 0;
  for (int i = 0; i < f.n; ++i) {
    const uint32_t id = corners[f.v[i]];
    if (n == 0 || ids[n - 1] != id) ids[n++] = id;
  }
  while (n > 1 && ids[n - 1] == ids[0]) --n;
  return n;
}

// Position of the smallest id among n.
int MinAt(const uint32_t* ids, int n) {
  return static_cast<int>(std::min_element(ids, ids + n) - ids);
}

// The 5-tet split when the diagonals of all six faces join corners of one of the two
// tetrahedra inscribed in the hexahedron.
int SplitHexFive(const uint32_t* c, uint32_t* out) {
  static constexpr int kInscribed[2][4] = {{0, 2, 5, 7}, {1, 3, 4, 6}};
  // The four other corners with their three neighbours, per inscribed tet.
  static constexpr int kCorners[2][4][4] = {
      {{1, 0, 2, 5}, {3, 0, 2, 7}, {4, 0, 5, 7}, {6, 2, 5, 7}},
      {{0, 1, 3, 4}, {2, 1, 3, 6}, {5, 1, 4, 6}, {7, 3, 4, 6}}};
  for (int a = 0; a < 8; ++a)
    for (int b = a + 1; b < 8; ++b)
      if (c[a] == c[b]) return 0;
  int side = -1;
  for (const Face& f : Faces(CellShape::kHex).face) {
    if (f.n != 4) break;
    uint32_t ids[4] = {c[f.v[0]], c[f.v[1]], c[f.v[2]], c[f.v[3]]};
    const int m = MinAt(ids, 4);
    const int s = (f.v[m] == 0 || f.v[m] == 2 || f.v[m] == 5 || f.v[m] == 7) ? 0 : 1;
    if (side >= 0 && s != side) return 0;
    side = s;
  }
  int n = 0;
  for (int k = 0; k < 4; ++k) out[n++] = c[kInscribed[side][k]];
  for (int t = 0; t < 4; ++t)
    for (int k = 0; k < 4; ++k) out[n++] = c[kCorners[side][t][k]];
  return 5;
}

struct TriKey {
  uint32_t a, b, c;  // sorted
  bool operator==(const TriKey&) const = default;
};
struct TriHash {
  size_t operator()(const TriKey& k) const {
    uint64_t h = k.a * 0x9E3779B97F4A7C15ull ^ (uint64_t(k.b) << 21) ^ (uint64_t(k.c) << 42);
    return static_cast<size_t>(h ^ (h >> 29));
  }
};
TriKey Key(uint32_t a, uint32_t b, uint32_t c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return {a, b, c};
}

std::string Ids(const uint32_t* ids, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    if (i) s += ' ';
    s += std::to_string(ids[i]);
  }
  return s;
}

}  // namespace

int SplitCell(CellShape shape, const uint32_t* corners, uint32_t* out) {
  if (IsTet(shape)) {
    std::copy_n(corners, 4, out);
    return 1;
  }
  if (shape == CellShape::kHex) {
    if (int n = SplitHexFive(corners, out)) return n;
  }
  const int nc = CornerCount(shape);
  const uint32_t apex = *std::min_element(corners, corners + nc);
  int n = 0;
  const FaceList& faces = Faces(shape);
  for (int fi = 0; fi < faces.count; ++fi) {
    uint32_t ids[6];
    const int k = FaceIds(faces.face[fi], corners, ids);
    if (k < 3 || std::find(ids, ids + k, apex) != ids + k) continue;
    const int m = MinAt(ids, k);
    for (int i = 1; i + 1 < k; ++i) {
      uint32_t* t = out + 4 * n++;
      t[0] = apex, t[1] = ids[m], t[2] = ids[(m + i) % k], t[3] = ids[(m + i + 1) % k];
    }
  }
  return n;
}

int SplitGridHex(const uint32_t corners[8], bool odd, int tets_per_hex, uint32_t* out) {
  if (tets_per_hex == 6) return SplitCell(CellShape::kHex, corners, out);
  static constexpr int kTets[2][5][4] = {
      {{0, 2, 5, 7}, {1, 0, 2, 5}, {3, 0, 2, 7}, {4, 0, 5, 7}, {6, 2, 5, 7}},
      {{1, 3, 4, 6}, {0, 1, 3, 4}, {2, 1, 3, 6}, {5, 1, 4, 6}, {7, 3, 4, 6}}};
  for (int t = 0; t < 5; ++t)
    for (int k = 0; k < 4; ++k) out[4 * t + k] = corners[kTets[odd][t][k]];
  return 5;
}

Status TetrahedralizeCells(RawMesh& raw) {
  const uint64_t nv = raw.num_vertices();
  const size_t ncells = raw.cell_shape.size();
  std::vector<uint64_t> by_shape(static_cast<size_t>(CellShape::kUnknown) + 1, 0);
  std::vector<CellShape> first_seen;
  bool has_tets = false, has_quads = false;
  size_t at = 0;
  for (size_t c = 0; c < ncells; ++c) {
    const CellShape s = raw.cell_shape[c];
    const int nc = CornerCount(s);
    for (int k = 0; k < nc; ++k)
      if (raw.cell_vertex[at + k] >= nv)
        return Status::Error(raw.source + ": cell " + std::to_string(c) + " (" + CellShapeName(s) +
                             ", 0-based in file order) refers to vertex " +
                             std::to_string(raw.cell_vertex[at + k]) + " but there are only " +
                             std::to_string(nv) + " vertices");
    if (by_shape[static_cast<size_t>(s)]++ == 0) first_seen.push_back(s);
    has_tets |= IsTet(s);
    has_quads |= !IsTet(s) && s != CellShape::kOtherVolume;
    at += static_cast<size_t>(nc);
  }

  // Where tetrahedra of the file meet a quadrilateral face, they must cut it the same way.
  std::unordered_set<TriKey, TriHash> tet_faces;
  if (has_tets && has_quads) {
    at = 0;
    for (size_t c = 0; c < ncells; ++c) {
      const CellShape s = raw.cell_shape[c];
      if (IsTet(s)) {
        const uint32_t* v = &raw.cell_vertex[at];
        for (const Face& f : Faces(s).face)
          if (f.n == 3) tet_faces.insert(Key(v[f.v[0]], v[f.v[1]], v[f.v[2]]));
      }
      at += static_cast<size_t>(CornerCount(s));
    }
  }

  std::vector<uint32_t> tets, tet_cell;
  tets.reserve(raw.cell_vertex.size() * 3);
  tet_cell.reserve(raw.cell_vertex.size());
  uint32_t buf[4 * kMaxTetsPerCell];
  at = 0;
  for (size_t c = 0; c < ncells; ++c) {
    const CellShape s = raw.cell_shape[c];
    const uint32_t* v = &raw.cell_vertex[at];
    if (!tet_faces.empty() && !IsTet(s)) {
      const FaceList& faces = Faces(s);
      for (int fi = 0; fi < faces.count; ++fi) {
        uint32_t q[6];
        if (faces.face[fi].n != 4 || FaceIds(faces.face[fi], v, q) != 4) continue;
        const int m = MinAt(q, 4);
        const uint32_t a = q[m], b = q[(m + 1) % 4], d = q[(m + 2) % 4], e = q[(m + 3) % 4];
        if (tet_faces.count(Key(b, d, e)) || tet_faces.count(Key(b, e, a)))
          return Status::Error(
              raw.source + ": cell " + std::to_string(c) + " (" + CellShapeName(s) +
              ", 0-based in file order) has the quadrilateral face " + Ids(q, 4) +
              ", which xmpvo cuts along " + std::to_string(a) + "-" + std::to_string(d) +
              " (its smallest vertex), but a tetrahedron beside it has a face on the other "
              "diagonal " +
              std::to_string(b) + "-" + std::to_string(e) +
              ": the mesh does not conform there. Split the tetrahedra next to it along the "
              "diagonal through the smaller vertex index, or export the mesh as tetrahedra");
      }
    }
    const int n = SplitCell(s, v, buf);
    tets.insert(tets.end(), buf, buf + 4 * n);
    tet_cell.insert(tet_cell.end(), static_cast<size_t>(n), static_cast<uint32_t>(c));
    at += static_cast<size_t>(CornerCount(s));
  }
  raw.tets = std::move(tets);
  raw.tet_cell = std::move(tet_cell);
  raw.split_cells_by_shape.clear();
  for (CellShape s : first_seen)
    raw.split_cells_by_shape.emplace_back(s, by_shape[static_cast<size_t>(s)]);
  raw.cell_shape.clear();
  raw.cell_vertex.clear();
  return Status::Ok();
}

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
#include "engine/audit/order_audit.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <new>
#include <optional>
#include <string>

#include "engine/audit/face_scene.h"
#include "engine/audit/point_location.h"
#include "engine/geometry/predicates.h"
#include "engine/mesh/topology.h"
#include "engine/util/parallel.h"
#include "engine/util/timer.h"

namespace xmpvo {

namespace {

// Generous relative bound on the rounding error of the double edge functions and
// triple products below (the true bound is a few units of 2^-53): decisions outside it are
// exact. Note: the watertightness argument needs plain IEEE arithmetic (no contraction to
// FMA, no -ffast-math); xmpvo builds with -std=c++20, where GCC does not contract.
constexpr double kRoundoff = 1e-14;
constexpr int kMaxWalk = 64;       // cells walked to bridge one gap in Embree's hits
constexpr double kTieEps = 1e-12;  // relative: crossings this close in t may be swapped
constexpr size_t kMaxExamples = 5;

struct Crossing {
  double t;
  uint32_t face, leave, enter;
};

// Orders a ray's face crossings by t (ties by face) and keeps one crossing per face, as both
// the all-hits trace and the walk need them.
void SortCrossings(std::vector<Crossing>* crossings) {
  std::sort(crossings->begin(), crossings->end(), [](const Crossing& x, const Crossing& y) {
    return x.t < y.t || (x.t == y.t && x.face < y.face);
  });
  crossings->erase(
      std::unique(crossings->begin(), crossings->end(),
                  [](const Crossing& x, const Crossing& y) { return x.face == y.face; }),
      crossings->end());
}

// Where the eye is: the cells whose closed tet contains it and, for each, the faces whose
// plane contains it (the eye is on them), with outward normals relative to the eye.
struct EyeFace {
  uint32_t cell;
  Vec3 n;
  double err;  // bound on the rounding of d . n for a unit d, plus the grazing margin
};
struct EyeLocation {
  std::vector<uint32_t> cells;  // sorted
  std::vector<EyeFace> faces;
};

enum class Cls : uint8_t { kMiss, kHit, kAmbiguous };

// What the walk reads of tet t, in one 64-byte line (a step of the walk touches this and
// the new vertex's position, not the tet, face and cell arrays): its vertices, and per
// face k (opposite vertex k) the face index, the cell across it (kNoCell: boundary), the
// face's stored vertex order as local indices (2 bits each) and whether t is its cell[2f].
struct alignas(64) WalkTet {
  uint32_t v[4];
  uint32_t face[4];
  uint32_t across[4];
  uint8_t order[4];  // bits 0-5: local index of stored vertex j at bits 2j; bit 6: t owns f
  // Face k's edge functions {w(b, c), w(c, a), w(a, b)} (a, b, c its stored vertices) as
  // indices into CellW::w (kEdgeIndex, + 6 for the negated value).
  uint8_t wedge[4][3];
};

// Everything one Run needs per ray, read-only.
struct RayContext {
  const TetMesh* mesh;
  const CellFaces* faces;
  Vec3 eye;
  const EyeLocation* where;
  double backoff;              // how far behind the eye Embree's float rays start
  const struct WalkTet* walk;  // per tet, what the walk reads (one cache line)
};

double Norm2(const Vec3& a) { return Dot(a, a); }

// Margins of the walk (AuditMode::kWalk): a decision this close to its threshold sends the
// ray to the all-hits path, so only clear-cut rays are decided by walking.
constexpr double kNearFactor = 64;    // x the edge and grazing thresholds of ClassifyFace
constexpr double kFloatGraze = 1e-5;  // |cos| below which Embree's float test is unsure

// One face as DecideFace needs it: its eye-relative vertices a, b, c in its stored order,
// their squared norms, b x c, and the three edge functions w = {d . (b x c), d . (c x a),
// d . (a x b)}. Each edge function is a function of the edge alone, evaluated the same way
// (up to an exact negation) in every face, which makes the decisions watertight, and lets
// the walk reuse the values of a cell's six edges for its four faces bit for bit.
struct FaceInput {
  const Vec3 *a, *b, *c;
  double na, nb, nc;
  Vec3 bxc;
  double w[3];
  uint32_t va, vb, vc;    // the vertices, for the exact fallback
  uint32_t inner, outer;  // cell[2f], cell[2f + 1]
};

// The ray-independent part of a face's decision, for one eye: det[a, b, c] (= (d . n) t)
// with its sign, exact when det is near 0 (|det| below its rounding bound ~ kRoundoff |a|
// |b| |c|, compared squared), |n|^2 for n = (b-a) x (c-a), and max(|a|^2, |b|^2, |c|^2).
struct FaceGeom {
  double det, nn, r2;
  int det_sign;
};

FaceGeom MakeFaceGeom(const RayContext& rc, const FaceInput& in) {
  const Vec3 &a = *in.a, &b = *in.b, &c = *in.c;
  FaceGeom g;
  g.r2 = std::max({in.na, in.nb, in.nc});
  g.det = Dot(a, in.bxc);
  g.det_sign = g.det > 0 ? 1 : (g.det < 0 ? -1 : 0);
  if (g.det * g.det <= 64 * kRoundoff * kRoundoff * in.na * in.nb * in.nc) {
    g.det_sign = -Orient3d(rc.mesh->position(in.va), rc.mesh->position(in.vb),
                           rc.mesh->position(in.vc), rc.eye.data());
  }
  g.nn = Norm2(Cross(Sub(b, a), Sub(c, a)));
  return g;
}

// Decides in double whether the ray eye + t d, t >= 0, crosses face f, and how, from its
// three edge functions w and its ray-independent data g. With `near`, also flags decisions
// within kNearFactor of a threshold. The walk calls it with g computed once per cell and
// eye, the all-hits path with g computed per call: the same arithmetic, the same bits.
inline Cls DecideFaceCore(double dn, uint32_t f, const double w[3], const FaceGeom& g,
                          uint32_t inner, uint32_t outer, Crossing* out, bool* near) {
  const double sum = w[0] + w[1] + w[2];  // = d . n, n = (b-a) x (c-a) outward of cell[2f]
  const double thr = kRoundoff * dn * g.r2 + kEdgeEps * std::abs(sum);
  int pos = 0, neg = 0;
  for (int k = 0; k < 3; ++k) {
    const double x = w[k];
    if (x > thr)
      ++pos;
    else if (x < -thr)
      ++neg;
    if (near && std::abs(x) <= kNearFactor * thr) *near = true;
  }
  if (pos > 0 && neg > 0) return Cls::kMiss;  // clearly outside the triangle
  // det's sign says on which side of the plane the eye is. A plane through the eye is
  // crossed only at t = 0, where the start cell (StartCell) already accounts for it.
  if (g.det_sign == 0) return Cls::kMiss;
  const double graze = kGrazeCos * kGrazeCos * dn * dn * g.nn;
  if (near && sum * sum <= kNearFactor * kNearFactor * graze) *near = true;
  if (sum * sum <= graze) return Cls::kAmbiguous;  // along the plane
  const int s = sum > 0 ? 1 : -1;
  if (g.det_sign != s) return Cls::kMiss;     // behind the eye
  if (pos + neg < 3) return Cls::kAmbiguous;  // through (or too near) an edge or vertex
  out->face = f;
  out->t = std::max(0.0, g.det / sum);
  out->leave = s > 0 ? inner : outer;
  out->enter = s > 0 ? outer : inner;
  return Cls::kHit;
}

// DecideFaceCore for three edge functions of one sign, each beyond kNearFactor times the
// face's threshold (WalkExit's clear case): the same decisions, without the edge tests.
inline Cls DecideClearFace(double dn, uint32_t f, const double w[3], const FaceGeom& g,
                           uint32_t inner, uint32_t outer, Crossing* out, bool* near) {
  const double sum = w[0] + w[1] + w[2];
  if (g.det_sign == 0) return Cls::kMiss;
  const double graze = kGrazeCos * kGrazeCos * dn * dn * g.nn;
  if (sum * sum <= kNearFactor * kNearFactor * graze) *near = true;
  if (sum * sum <= graze) return Cls::kAmbiguous;
  const int s = sum > 0 ? 1 : -1;
  if (g.det_sign != s) return Cls::kMiss;
  out->face = f;
  out->t = std::max(0.0, g.det / sum);
  out->leave = s > 0 ? inner : outer;
  out->enter = s > 0 ? outer : inner;
  return Cls::kHit;
}

inline Cls DecideFace(const RayContext& rc, double dn, uint32_t f, const FaceInput& in,
                      Crossing* out, bool* near) {
  return DecideFaceCore(dn, f, in.w, MakeFaceGeom(rc, in), in.inner, in.outer, out, near);
}

Vec3 EyeRelative(const RayContext& rc, uint32_t v) {
  const double* p = rc.mesh->position(v);
  return {p[0] - rc.eye[0], p[1] - rc.eye[1], p[2] - rc.eye[2]};
}

// DecideFace for one face, its inputs computed here.
Cls ClassifyFace(const RayContext& rc, const Vec3& d, double dn, uint32_t f, Crossing* out,
                 bool* near = nullptr) {
  const uint32_t* v = &rc.faces->vertex[3 * size_t(f)];
  const Vec3 a = EyeRelative(rc, v[0]), b = EyeRelative(rc, v[1]), c = EyeRelative(rc, v[2]);
  FaceInput in{&a,
               &b,
               &c,
               Norm2(a),
               Norm2(b),
               Norm2(c),
               Cross(b, c),
               {},
               v[0],
               v[1],
               v[2],
               rc.faces->cell[2 * size_t(f)],
               rc.faces->cell[2 * size_t(f) + 1]};
  in.w[0] = Dot(d, in.bxc);
  in.w[1] = Dot(d, Cross(c, a));
  in.w[2] = Dot(d, Cross(a, b));
  return DecideFace(rc, dn, f, in, out, near);
}

// The one crossing by which the ray leaves (`leaving`) or enters cell x, or false when
// there is none or it cannot be decided.
bool CellCrossing(const RayContext& rc, const Vec3& d, double dn, uint32_t x, bool leaving,
                  Crossing* out) {
  int found = 0;
  for (int k = 0; k < 4; ++k) {
    Crossing c;
    const Cls cls = ClassifyFace(rc, d, dn, rc.faces->tet_face[4 * size_t(x) + k], &c);
    if (cls == Cls::kAmbiguous) return false;
    if (cls == Cls::kHit && (leaving ? c.leave : c.enter) == x) {
      *out = c;
      ++found;
    }
  }
  return found == 1;
}

// The cell the ray from the eye enters first, eye + epsilon d, or kNoCell (a void or
// outside). False when d runs (nearly) in the plane of a face through the eye. Exact up to
// the stated margins: with the eye on faces, edges or vertices it is the one eye cell for
// which d points into the tet across every face through the eye.
bool StartCell(const EyeLocation& where, const Vec3& d, double dn, uint32_t* start) {
  *start = kNoCell;
  if (where.faces.empty()) {  // inside one cell, or in no cell at all
    if (!where.cells.empty()) *start = where.cells[0];
    return true;
  }
  int found = 0;
  for (uint32_t cell : where.cells) {
    bool inward = true;
    for (const EyeFace& f : where.faces) {
      if (f.cell != cell) continue;
      const double s = Dot(d, f.n);
      if (std::abs(s) <= f.err * dn) return false;
      inward = inward && s < 0;
    }
    if (inward) {
      *start = cell;
      ++found;
    }
  }
  return found <= 1;
}

struct RayScratch {
  std::vector<Crossing> crossings, back;
  std::vector<uint32_t> cells;  // along the ray, nearest first
};

enum class Trace : uint8_t { kOk, kAmbiguous };

// Builds the sequence of cells along the ray eye + t d from Embree's candidate faces.
Trace TraceCells(const RayContext& rc, const Vec3& d, const std::vector<uint32_t>& hit_faces,
                 RayScratch& s, bool* walked) {
  const double dn = Length(d);
  s.crossings.clear();
  s.cells.clear();
  for (uint32_t f : hit_faces) {
    Crossing c;
    const Cls cls = ClassifyFace(rc, d, dn, f, &c);
    if (cls == Cls::kAmbiguous) return Trace::kAmbiguous;
    if (cls == Cls::kHit) s.crossings.push_back(c);
  }
  SortCrossings(&s.crossings);

  // Where the ray starts.
  uint32_t cur;
  if (!StartCell(*rc.where, d, dn, &cur)) return Trace::kAmbiguous;
  if (cur != kNoCell) s.cells.push_back(cur);

  double t_prev = 0;
  auto step = [&](const Crossing& c) {
    cur = c.enter;
    t_prev = c.t;
    if (cur != kNoCell) s.cells.push_back(cur);
  };
  // Walks from `cur` to the cell `target` (kNoCell: out of the mesh), over crossings with
  // t in [t_prev, t_max]: the faces Embree's float test missed.
  auto bridge = [&](uint32_t target, double t_max) {
    for (int steps = 0; cur != target; ++steps) {
      if (steps >= kMaxWalk) return false;
      *walked = true;
      Crossing x;
      if (cur != kNoCell) {
        if (!CellCrossing(rc, d, dn, cur, true, &x) || x.t < t_prev || x.t > t_max) return false;
        step(x);
        continue;
      }
      // In a void, heading for a cell: walk back from it to the face the ray entered by.
      s.back.clear();
      for (uint32_t y = target;;) {
        if (int(s.back.size()) >= kMaxWalk || !CellCrossing(rc, d, dn, y, false, &x) ||
            x.t < t_prev || x.t > t_max)
          return false;
        s.back.push_back(x);
        if (x.leave == kNoCell) break;
        y = x.leave;
      }
      for (auto it = s.back.rbegin(); it != s.back.rend(); ++it) step(*it);
    }
    return true;
  };

  for (size_t i = 0; i < s.crossings.size(); ++i) {
    if (s.crossings[i].leave != cur) {
      // Crossings at the same t (up to rounding) may come in either order, e.g. the two
      // coincident faces of a non-conforming crack: take the one that continues the chain.
      for (size_t j = i + 1;
           j < s.crossings.size() && s.crossings[j].t <= s.crossings[i].t * (1 + kTieEps); ++j)
        if (s.crossings[j].leave == cur) {
          std::swap(s.crossings[i], s.crossings[j]);
          break;
        }
    }
    const Crossing& c = s.crossings[i];
    if (c.leave != cur && !bridge(c.leave, c.t)) return Trace::kAmbiguous;
    step(c);
  }
  if (cur != kNoCell && !bridge(kNoCell, std::numeric_limits<double>::infinity()))
    return Trace::kAmbiguous;
  return Trace::kOk;
}

// Edge (i, j), i < j, of a tet's local vertices: index into CellGeom::e.
constexpr int kEdgeIndex[4][4] = {{-1, 0, 1, 2}, {0, -1, 3, 4}, {1, 3, -1, 5}, {2, 4, 5, -1}};

// kMixedFaces[s]: the faces k (bit k; face k opposite vertex k) whose three edge functions
// have mixed signs when the six w_ij (kEdgeIndex order) have the signs s (bit: negative)
// and none is 0. A face's vertex order only flips all three signs, so it does not matter.
struct MixedFacesTable {
  uint8_t v[64];
  constexpr MixedFacesTable() : v() {
    for (unsigned s = 0; s < 64; ++s)
      for (int k = 0; k < 4; ++k) {
        const auto& l = kTetFace[k];
        int neg = 0;
        for (int j = 0; j < 3; ++j) {
          const int p = l[j], q = l[(j + 1) % 3];
          const int e = kEdgeIndex[p < q ? p : q][p < q ? q : p];
          neg += int((s >> e) & 1) ^ int(p > q);
        }
        if (neg != 0 && neg != 3) v[s] = uint8_t(v[s] | (1 << k));
      }
  }
};
constexpr MixedFacesTable kMixedTable;
constexpr const uint8_t* kMixedFaces = kMixedTable.v;

// What the walk needs of cell x for every ray, for one eye: the cross products p_i x p_j of
// its eye-relative vertices (i < j; a ray's edge function is then one dot product,
// w_ij = d . (p_i x p_j), bit for bit what ClassifyFace computes: Cross(q, p) is
// -Cross(p, q) exactly), the largest squared vertex norm, and each face's FaceGeom (face k
// opposite vertex k, its vertices in stored order). One 256-byte record.
struct CellGeom {
  Vec3 e[6];
  double det[4], nn[4], fr2[4];
  double r2;
  int8_t det_sign[4];
  uint32_t cell;  // the tag: kNoCell when empty
};

void MakeCellGeom(const RayContext& rc, uint32_t x, CellGeom* g) {
  const WalkTet& wt = rc.walk[x];
  Vec3 p[4];
  double n2[4];
  for (int i = 0; i < 4; ++i) {
    p[i] = EyeRelative(rc, wt.v[i]);
    n2[i] = Norm2(p[i]);
  }
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) g->e[kEdgeIndex[i][j]] = Cross(p[i], p[j]);
  g->r2 = std::max({n2[0], n2[1], n2[2], n2[3]});
  for (int k = 0; k < 4; ++k) {
    const uint8_t o = wt.order[k];
    const int l0 = o & 3, l1 = (o >> 2) & 3, l2 = (o >> 4) & 3;
    const Vec3& ce = g->e[kEdgeIndex[std::min(l1, l2)][std::max(l1, l2)]];
    const Vec3 bxc = l1 < l2 ? ce : Vec3{-ce[0], -ce[1], -ce[2]};
    FaceInput in{&p[l0], &p[l1], &p[l2], n2[l0], n2[l1], n2[l2], bxc, {},
                 wt.v[l0], wt.v[l1], wt.v[l2], 0, 0};
    const FaceGeom fg = MakeFaceGeom(rc, in);
    g->det[k] = fg.det, g->nn[k] = fg.nn, g->fr2[k] = fg.r2;
    g->det_sign[k] = static_cast<int8_t>(fg.det_sign);
  }
  g->cell = x;
}

// The CellGeom of recently walked cells, per thread, direct-mapped by cell index (cells are
// numbered in space-filling order, so a ray's neighbours, which walk mostly the same cells,
// find them here). Its contents depend on the mesh and the eye only, so they are valid
// across the rays of one Run; `run` tells Runs apart.
struct CellGeomCache {
  static constexpr uint32_t kSize = 4096;
  uint64_t run = 0;
  std::vector<CellGeom> slots;

  const CellGeom& Get(const RayContext& rc, uint32_t x) {
    CellGeom& g = slots[x & (kSize - 1)];
    if (g.cell != x) MakeCellGeom(rc, x, &g);
    return g;
  }
  void Reset(uint64_t new_run) {
    if (slots.empty()) slots.resize(kSize);
    for (CellGeom& g : slots) g.cell = kNoCell;
    run = new_run;
  }
};

// The edge functions of cell x for ray d: w[kEdgeIndex[i][j]] = d . (p_i x p_j), i < j, and
// w[6 + that] = its negation (= d . (p_j x p_i) exactly), so a face's three are loads.
struct CellW {
  double w[12];
  void Set(const Vec3& d, const CellGeom& g) {
    for (int k = 0; k < 6; ++k) w[k] = Dot(d, g.e[k]);
    for (int k = 0; k < 6; ++k) w[6 + k] = -w[k];
  }
};

// CellCrossing(leaving) for the walk, bit-identical in its decisions, skipping the face the
// ray entered by (decided when it was the previous cell's exit): the one face by which the
// ray leaves cell x. False when there is none, several, an ambiguous face, or a decision
// close to its threshold.
bool WalkExit(const RayContext& rc, double dn, uint32_t x, const CellGeom& g, const CellW& c,
              uint32_t entry_face, Crossing* out) {
  const WalkTet& wt = rc.walk[x];
  // A bound on every face's threshold (DecideFace's thr <= this / kNearFactor): when all
  // six edge functions clear it, a face whose edge functions have mixed signs is a clear
  // miss with no near decision, exactly as DecideFace would find, without calling it.
  const double sw = ((std::abs(c.w[0]) + std::abs(c.w[1])) + (std::abs(c.w[2]) + std::abs(c.w[3]))) +
                    (std::abs(c.w[4]) + std::abs(c.w[5]));
  const double bound = 1.01 * kNearFactor * (kRoundoff * dn * g.r2 + kEdgeEps * sw);
  const double least = std::min({std::abs(c.w[0]), std::abs(c.w[1]), std::abs(c.w[2]),
                                 std::abs(c.w[3]), std::abs(c.w[4]), std::abs(c.w[5])});
  // The faces to decide: all but the entry face; when clear (no edge function is 0), only
  // those whose edge functions agree in sign.
  const bool clear = least > bound;
  unsigned todo = 0xF;
  if (clear) {
    unsigned sgn = 0;
    for (int k = 0; k < 6; ++k) sgn |= unsigned(c.w[k] < 0) << k;
    todo = ~kMixedFaces[sgn] & 0xF;
  }
  for (int k = 0; k < 4; ++k) todo &= ~(unsigned(wt.face[k] == entry_face) << k);
  int found = 0;
  bool near = false;
  for (; todo; todo &= todo - 1) {
    const int k = __builtin_ctz(todo);
    const uint32_t f = wt.face[k];
    const bool owner = (wt.order[k] >> 6) & 1;
    const FaceGeom fg{g.det[k], g.nn[k], g.fr2[k], g.det_sign[k]};
    const double w3[3] = {c.w[wt.wedge[k][0]], c.w[wt.wedge[k][1]], c.w[wt.wedge[k][2]]};
    Crossing h;
    const uint32_t inner = owner ? x : wt.across[k], outer = owner ? wt.across[k] : x;
    // When clear, every |w| exceeds kNearFactor x this face's threshold (its r2 and |sum|
    // are at most the cell's r2 and sw): DecideFaceCore's edge tests all pass unflagged.
    const Cls cls = clear ? DecideClearFace(dn, f, w3, fg, inner, outer, &h, &near)
                          : DecideFaceCore(dn, f, w3, fg, inner, outer, &h, &near);
    if (cls == Cls::kAmbiguous || near) return false;
    if (cls == Cls::kHit && h.leave == x) {
      *out = h;
      ++found;
    }
  }
  return found == 1;
}

enum class WalkTrace : uint8_t { kOk, kUnsure, kWalking };

// One ray's walk (AuditMode::kWalk), advanced one crossing at a time: the cells along the
// ray from Embree's BOUNDARY candidate faces, walking the mesh between them. kOk only when
// every decision is clear of its threshold (see order_audit.h): then s->cells is what
// TraceCells computes from all hits. kUnsure: decide the ray with all hits. (Walking the
// rays of a batch in turns, to overlap their steps, measured no faster: a step is bound by
// its arithmetic, the cell data being in the CellGeomCache.)
struct RayWalk {
  Vec3 d;
  double dn = 0, t_prev = 0;
  uint32_t cur = kNoCell, entry_face = kNoCell;
  size_t next = 0, steps = 0, limit = 0;  // the next boundary crossing; steps so far
  RayScratch* s = nullptr;

  // Classifies the boundary hits and finds the start cell: kWalking, or kUnsure.
  WalkTrace Begin(const RayContext& rc, const Vec3& dir, const std::vector<uint32_t>& boundary_hits,
                  RayScratch* scratch) {
    d = dir;
    s = scratch;
    dn = Length(d);
    s->crossings.clear();
    s->cells.clear();
    for (uint32_t f : boundary_hits) {
      Crossing c;
      bool near = false;
      const Cls cls = ClassifyFace(rc, d, dn, f, &c, &near);
      if (cls == Cls::kAmbiguous || near) return WalkTrace::kUnsure;
      // Embree decides in float. A face it reports that is no crossing in double lies
      // within float error of the ray (near an edge, or just behind the eye): its neighbour
      // across that edge may be the face really crossed and may have gone unreported
      // (Embree's watertight test reports at least one of them). A missed exit is caught
      // by the walk (it leaves through a face that must be the next one reported), a missed
      // entry only this way. Grazing faces: Embree's float t is unreliable there.
      if (cls == Cls::kMiss) return WalkTrace::kUnsure;
      const uint32_t* v = &rc.faces->vertex[3 * size_t(f)];
      const Vec3 a = EyeRelative(rc, v[0]), b = EyeRelative(rc, v[1]), cc = EyeRelative(rc, v[2]);
      const Vec3 n = Cross(Sub(b, a), Sub(cc, a));
      const double dnn = Dot(d, n);
      if (dnn * dnn <= kFloatGraze * kFloatGraze * dn * dn * Norm2(n)) return WalkTrace::kUnsure;
      if (c.t * dn <= 4 * rc.backoff) return WalkTrace::kUnsure;  // Embree's near-eye margin
      s->crossings.push_back(c);
    }
    SortCrossings(&s->crossings);
    if (!StartCell(*rc.where, d, dn, &cur)) return WalkTrace::kUnsure;
    if (cur != kNoCell) s->cells.push_back(cur);
    t_prev = 0;
    entry_face = kNoCell;
    next = 0;
    steps = 0;
    limit = size_t(rc.mesh->num_tets()) + s->crossings.size();
    return WalkTrace::kWalking;
  }

  // One crossing: kWalking, or the verdict of the walk when it ends here.
  WalkTrace Step(const RayContext& rc, CellGeomCache& cache, uint64_t* walked_cells) {
    if (steps++ > limit) return WalkTrace::kUnsure;
    if (cur == kNoCell) return Enter();
    const CellGeom& g = cache.Get(rc, cur);
    CellW c;
    c.Set(d, g);
    Crossing x;
    if (!WalkExit(rc, dn, cur, g, c, entry_face, &x)) return WalkTrace::kUnsure;
    return Leave(x, walked_cells);
  }

  // Outside or in a void: only a boundary face leads in.
  WalkTrace Enter() {
    if (next == s->crossings.size()) return WalkTrace::kOk;
    const Crossing x = s->crossings[next++];
    if (x.leave != kNoCell) return WalkTrace::kUnsure;
    return Advance(x);
  }

  // The ray leaves cur by crossing x (WalkExit's answer).
  WalkTrace Leave(const Crossing& x, uint64_t* walked_cells) {
    ++*walked_cells;
    if (x.enter == kNoCell) {  // leaving the mesh: must be the boundary face Embree found
      if (next == s->crossings.size() || s->crossings[next].face != x.face)
        return WalkTrace::kUnsure;
      ++next;
    }
    return Advance(x);
  }

  WalkTrace Advance(const Crossing& x) {
    // Strictly increasing t with a margin: then sorting all hits by t gives this chain.
    if (!(x.t > t_prev * (1 + 4 * kTieEps))) return WalkTrace::kUnsure;
    cur = x.enter;
    t_prev = x.t;
    entry_face = x.face;
    if (cur != kNoCell) s->cells.push_back(cur);
    return WalkTrace::kWalking;
  }
};

// The walk of a camera batch (up to kPacketLanes rays of a 4 x 4 pixel tile) as a packet:
// neighbouring rays cross mostly the same cells in the same sequence, so each round takes
// the cell of the walking ray farthest behind (least t) and steps every ray of the batch
// that is in that cell at once: the cell's CellGeom is looked up once, and its six edge
// functions, the clear test and the four faces' decisions are computed for all lanes in
// SIMD (PacketExitCodes). A lane's decisions are the scalar WalkExit's, the same
// arithmetic in the same order on the same values (IEEE doubles, no contraction), so the
// same bits; a lane that is not clear (an edge function near its threshold) takes the
// scalar WalkExit. Rays that part (another exit face, a void) are stepped in later rounds
// with the others in their cell, and meet again when they re-enter a common cell. Which
// rays share a round changes no lane's decisions, so the verdicts do not depend on it.
constexpr int kPacketLanes = 16;

struct PacketRays {  // a round's rays by component
  alignas(64) double dx[kPacketLanes], dy[kPacketLanes], dz[kPacketLanes], dn[kPacketLanes];
  alignas(64) int64_t entry_face[kPacketLanes];  // the face each ray entered its cell by
};

// PacketExitCodes' answer per lane: bit 14 clear (WalkExit's `least > bound`); when clear,
// bit 15 "exactly one face to decide leaves the cell and none is near a threshold" (WalkExit
// returns true), bits 16-17 that face (local index) and `t` its crossing's t.
struct PacketCodes {
  alignas(64) double t[kPacketLanes];
  alignas(64) int64_t code[kPacketLanes];
};

// Four lanes of doubles and their masks (GCC vector extensions: one AVX2 register in the
// AVX2 clone below, two SSE2 registers in the default one).
// (For the rest of this file: the helpers are always inlined and the vectors never cross a
// call between the clones, so no ABI is crossed; GCC warns at the end of the file.)
#pragma GCC diagnostic ignored "-Wpsabi"
typedef double D4 __attribute__((vector_size(32)));
typedef int64_t L4 __attribute__((vector_size(32)));

inline __attribute__((always_inline)) D4 Load4(const double* p) {
  D4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline __attribute__((always_inline)) D4 Abs4(D4 x) {
  return (D4)((L4)x & std::numeric_limits<int64_t>::max());
}
inline __attribute__((always_inline)) D4 Min4(D4 a, D4 b) { return b < a ? b : a; }  // std::min

// WalkExit's clear case for cell `wt` with geometry `g`, for lanes [0, 4 * blocks) of `r`,
// four lanes at a time. Neither clone has FMA and -ffp-contract=off forbids fusing, so every
// lane rounds exactly as the scalar code: the expressions below are those of WalkExit and
// DecideClearFace, operation for operation. Where WalkExit takes the faces to decide from
// kMixedFaces, this tests the same signs directly (in the clear case no edge function is 0:
// a face is mixed exactly when its three signed edge functions differ in sign).
__attribute__((target_clones("avx2", "default"))) void PacketExitCodes(const PacketRays& r,
                                                                       int blocks,
                                                                       const CellGeom& g,
                                                                       const WalkTet& wt,
                                                                       PacketCodes* out) {
  // Face k's edge functions w[wedge] (index + 6: negated), as WalkExit loads them.
  int fe[4][3];
  double fm[4][3];
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 3; ++j) {
      const int i = wt.wedge[k][j];
      fe[k][j] = i < 6 ? i : i - 6;
      fm[k][j] = i < 6 ? 1.0 : -1.0;  // exact negation
    }
  int64_t hit_pos[4], hit_neg[4], decided[4];
  for (int k = 0; k < 4; ++k) {
    const int ds = g.det_sign[k];
    const bool owner = (wt.order[k] >> 6) & 1;
    // A crossing leaving the cell: sum's sign equals det's and points out of this cell.
    hit_pos[k] = ds > 0 && owner ? -1 : 0;
    hit_neg[k] = ds < 0 && !owner ? -1 : 0;
    decided[k] = ds != 0 ? -1 : 0;  // det_sign 0: DecideClearFace's miss, before `near`
  }
  const double r2 = g.r2;
  for (int b = 0; b < blocks; ++b) {
    const int o = 4 * b;
    const D4 dx = Load4(r.dx + o), dy = Load4(r.dy + o), dz = Load4(r.dz + o),
             dn = Load4(r.dn + o);
    L4 entry;
    std::memcpy(&entry, r.entry_face + o, sizeof entry);
    D4 w[6];
    for (int e = 0; e < 6; ++e) w[e] = dx * g.e[e][0] + dy * g.e[e][1] + dz * g.e[e][2];
    const D4 a0 = Abs4(w[0]), a1 = Abs4(w[1]), a2 = Abs4(w[2]), a3 = Abs4(w[3]), a4 = Abs4(w[4]),
             a5 = Abs4(w[5]);
    const D4 sw = ((a0 + a1) + (a2 + a3)) + (a4 + a5);
    const D4 bound = 1.01 * kNearFactor * (kRoundoff * dn * r2 + kEdgeEps * sw);
    const D4 least = Min4(Min4(Min4(a0, a1), Min4(a2, a3)), Min4(a4, a5));
    const L4 clear = least > bound;
    const D4 graze0 = kGrazeCos * kGrazeCos * dn * dn;
    L4 near{}, hits{}, face{};
    D4 tsum = {1, 1, 1, 1}, tdet = {0, 0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      const D4 v0 = fm[k][0] * w[fe[k][0]], v1 = fm[k][1] * w[fe[k][1]],
               v2 = fm[k][2] * w[fe[k][2]];
      const D4 sum = (v0 + v1) + v2;
      // To decide: not mixed (three signs alike), not the entry face.
      const L4 n0 = v0 < 0, n1 = v1 < 0, n2 = v2 < 0;
      const L4 todo = ~((n0 ^ n1) | (n0 ^ n2)) & ~(entry == int64_t(wt.face[k]));
      const D4 graze = graze0 * g.nn[k];
      const L4 pos = sum > 0;
      near |= todo & (sum * sum <= kNearFactor * kNearFactor * graze) & decided[k];
      const L4 hit = todo & ((pos & hit_pos[k]) | (~pos & hit_neg[k]));
      hits -= hit;  // counts the hits (a mask is -1)
      face = hit ? L4{k, k, k, k} : face;
      tsum = hit ? sum : tsum;
      tdet = hit ? D4{g.det[k], g.det[k], g.det[k], g.det[k]} : tdet;
    }
    const D4 q = tdet / tsum;
    const D4 t = 0.0 < q ? q : D4{0, 0, 0, 0};  // std::max(0.0, q)
    const L4 ok = clear & ~near & (hits == 1);
    const L4 code = (clear & (int64_t(1) << 14)) | (ok & (int64_t(1) << 15)) | (face << 16);
    std::memcpy(&out->t[o], &t, sizeof t);
    std::memcpy(&out->code[o], &code, sizeof code);
  }
}

// The rays of one batch walked as a packet: walks[k] (begun, states[k] kWalking) until every
// lane has its WalkTrace, as RayWalk::Step would give it. The lanes' cells and t are kept by
// lane, and the rounds choose by bit masks: which lanes are in a round changes every few
// steps, and branches on it would mostly be mispredicted.
void WalkPacket(const RayContext& rc, CellGeomCache& cache, int m, RayWalk* walks,
                WalkTrace* states, uint64_t* walked_cells, uint64_t* packet_cells) {
  constexpr int L = kPacketLanes;
  constexpr double kDone = std::numeric_limits<double>::infinity();
  PacketRays pr, q;
  uint32_t cur[L];
  double tp[L];  // t of the last crossing; kDone for lanes that finished
  unsigned walking = 0;
  for (int l = 0; l < L; ++l) {
    const RayWalk& w = walks[l < m ? l : 0];
    pr.dx[l] = w.d[0], pr.dy[l] = w.d[1], pr.dz[l] = w.d[2], pr.dn[l] = w.dn;
    const bool on = l < m && states[l] == WalkTrace::kWalking;
    walking |= unsigned(on) << l;
    cur[l] = on ? walks[l].cur : kNoCell;
    tp[l] = on ? walks[l].t_prev : kDone;
  }
  auto sync = [&](int k) {
    const bool on = states[k] == WalkTrace::kWalking;
    walking = (walking & ~(1u << k)) | (unsigned(on) << k);
    cur[k] = on ? walks[k].cur : kNoCell;
    tp[k] = on ? walks[k].t_prev : kDone;
  };
  auto lanes_in = [&](uint32_t cell) {
    unsigned mask = 0;
    for (int l = 0; l < L; ++l) mask |= unsigned(cur[l] == cell) << l;
    return mask & walking;
  };
  PacketCodes pc;
  while (walking) {
    // Lanes in a void or outside: only boundary crossings, stepped one by one.
    for (unsigned v = lanes_in(kNoCell); v; v &= v - 1) {
      const int k = __builtin_ctz(v);
      while (states[k] == WalkTrace::kWalking && walks[k].cur == kNoCell)
        states[k] = walks[k].Step(rc, cache, walked_cells);
      sync(k);
    }
    if (!walking) return;
    // The lane farthest behind leads: lanes that parted meet again in its cell.
    double least = kDone;
    for (int l = 0; l < L; ++l) least = std::min(least, tp[l]);
    unsigned at_least = 0;
    for (int l = 0; l < L; ++l) at_least |= unsigned(tp[l] == least) << l;
    const int lead = __builtin_ctz(at_least & walking);
    const uint32_t x = cur[lead];
    const unsigned group = lanes_in(x);
    if (!(group & (group - 1))) {  // alone in its cell: the scalar step is cheaper
      states[lead] = walks[lead].Step(rc, cache, walked_cells);
      sync(lead);
      continue;
    }
    const CellGeom& g = cache.Get(rc, x);
    const WalkTet& wt = rc.walk[x];
    // The round's lanes packed to the front (a block of 4 padded with the last one).
    int lane[L];
    int n = 0;
    for (unsigned left = group; left; left &= left - 1) {
      const int k = __builtin_ctz(left);
      q.dx[n] = pr.dx[k], q.dy[n] = pr.dy[k], q.dz[n] = pr.dz[k], q.dn[n] = pr.dn[k];
      q.entry_face[n] = walks[k].entry_face;
      lane[n++] = k;
    }
    const int blocks = (n + 3) / 4;
    for (int j = n; j < 4 * blocks; ++j) {
      q.dx[j] = q.dx[n - 1], q.dy[j] = q.dy[n - 1], q.dz[j] = q.dz[n - 1], q.dn[j] = q.dn[n - 1];
      q.entry_face[j] = q.entry_face[n - 1];
    }
    PacketExitCodes(q, blocks, g, wt, &pc);
    for (int j = 0; j < n; ++j) {
      const int k = lane[j];
      RayWalk& w = walks[k];
      if (w.steps++ > w.limit) {
        states[k] = WalkTrace::kUnsure;
        sync(k);
        continue;
      }
      const int64_t code = pc.code[j];
      Crossing c;
      bool ok = true;
      if (!((code >> 14) & 1)) {  // not clear: the scalar decision
        CellW cw;
        cw.Set(w.d, g);
        ok = WalkExit(rc, w.dn, x, g, cw, w.entry_face, &c);
      } else {
        ok = (code >> 15) & 1;
        if (ok) {
          const int f = int(code >> 16) & 3;
          c.face = wt.face[f];
          c.t = pc.t[j];
          c.leave = x;
          c.enter = wt.across[f];
          ++*packet_cells;
        }
      }
      states[k] = ok ? w.Leave(c, walked_cells) : WalkTrace::kUnsure;
      sync(k);
    }
  }
}

// Once there are `at_least` examples, sorts them by ray and keeps the first kMaxExamples.
void KeepLowest(std::vector<AuditExample>& examples, size_t at_least) {
  if (examples.size() < at_least) return;
  std::sort(examples.begin(), examples.end(),
            [](const AuditExample& a, const AuditExample& b) { return a.ray < b.ray; });
  if (examples.size() > kMaxExamples) examples.resize(kMaxExamples);
}

}  // namespace

Result<AuditMode> ParseAuditMode(const std::string& name) {
  if (name == "walk") return AuditMode::kWalk;
  if (name == "all-hits") return AuditMode::kAllHits;
  return Status::Error("unknown audit mode '" + name + "': expected walk or all-hits");
}

Vec3 SphereRayDirection(uint64_t i, uint64_t n) {
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double z = 1.0 - (2.0 * double(i) + 1.0) / double(n);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double phi = golden * double(i);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

struct OrderAudit::Impl : MeshFaceScenes {
  double build_ms = 0;
  std::vector<uint32_t> boundary_faces;            // faces with one cell
  std::vector<WalkTet> walk_tets;                  // per tet, for the walk
  std::unique_ptr<FaceScenePool> boundary_scenes;  // the walk's scenes: boundary faces only

  EyeLocation Locate(const Vec3& eye) const;
};

EyeLocation OrderAudit::Impl::Locate(const Vec3& eye) const {
  EyeLocation where;
  for (int k = 0; k < 3; ++k)
    if (eye[k] < bbox.lo[k] || eye[k] > bbox.hi[k]) return where;
  const TetMesh& m = *mesh;
  for (const LocatedCell& lc : LocatePoint(m, eye)) {
    const uint32_t t = lc.tet;
    const uint32_t* v = m.tet(t);
    where.cells.push_back(t);
    for (int f = 0; f < 4; ++f) {
      if (!(lc.on_faces >> f & 1)) continue;
      const auto& lf = kTetFace[f];
      Vec3 p[3];
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) p[j][k] = m.position(v[lf[j]])[k] - eye[k];
      const Vec3 e1 = Sub(p[1], p[0]), e2 = Sub(p[2], p[0]), n = Cross(e1, e2);
      where.faces.push_back(
          {t, n, 16 * kRoundoff * Length(e1) * Length(e2) + kGrazeCos * Length(n)});
    }
  }
  return where;
}

OrderAudit::OrderAudit(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OrderAudit::OrderAudit(OrderAudit&&) noexcept = default;
OrderAudit& OrderAudit::operator=(OrderAudit&&) noexcept = default;
OrderAudit::~OrderAudit() = default;

double OrderAudit::build_ms() const { return impl_->build_ms; }
const TetMesh& OrderAudit::mesh() const { return *impl_->mesh; }

Result<OrderAudit> OrderAudit::Create(const TetMesh& mesh) {
  Timer timer;
  auto impl = std::make_unique<Impl>();
  try {
    if (Status st = impl->Build(mesh); !st.ok()) return st;
    const Vec3 centre = Scale(Add(impl->bbox.lo, impl->bbox.hi), 0.5);
    for (uint32_t f = 0; f < impl->faces.num_faces; ++f)
      if (impl->faces.cell[2 * size_t(f) + 1] == kNoCell) impl->boundary_faces.push_back(f);
    const CellFaces& cf = impl->faces;
    impl->walk_tets.resize(mesh.num_tets());
    ParallelFor<uint32_t>(0, mesh.num_tets(), 4096, [&](uint32_t t) {
      WalkTet& w = impl->walk_tets[t];
      for (int k = 0; k < 4; ++k) w.v[k] = mesh.tet(t)[k];
      for (int k = 0; k < 4; ++k) {
        const uint32_t f = cf.tet_face[4 * size_t(t) + k];
        const bool owner = cf.cell[2 * size_t(f)] == t;
        w.face[k] = f;
        w.across[k] = owner ? cf.cell[2 * size_t(f) + 1] : cf.cell[2 * size_t(f)];
        uint8_t o = owner ? 64 : 0;
        for (int j = 0; j < 3; ++j) {
          const uint32_t vj = cf.vertex[3 * size_t(f) + j];
          const int local = vj == w.v[0] ? 0 : vj == w.v[1] ? 1 : vj == w.v[2] ? 2 : 3;
          o = uint8_t(o | (local << (2 * j)));
        }
        w.order[k] = o;
        const int l[3] = {o & 3, (o >> 2) & 3, (o >> 4) & 3};
        for (int j = 0; j < 3; ++j) {  // edge (l[j+1], l[j+2]): w(b, c), w(c, a), w(a, b)
          const int p = l[(j + 1) % 3], q = l[(j + 2) % 3];
          w.wedge[k][j] = uint8_t(kEdgeIndex[std::min(p, q)][std::max(p, q)] + (p < q ? 0 : 6));
        }
      }
    });
    impl->boundary_scenes =
        std::make_unique<FaceScenePool>(impl->device, mesh, impl->faces, &impl->boundary_faces);
    // The walk's scene now; the all-hits scene (several times larger) on first need.
    if (Status st = impl->boundary_scenes->Prepare(centre); !st.ok()) return st;
  } catch (const std::bad_alloc&) {
    return Status::Error(mesh.source + ": out of memory building the audit's face scene");
  }
  impl->build_ms = timer.ms();
  return OrderAudit(std::move(impl));
}

Result<AuditResult> OrderAudit::Run(const std::vector<uint32_t>& order_tets,
                                    const AuditRays& rays) const {
  Timer timer;
  const Impl& im = *impl_;
  const TetMesh& mesh = *im.mesh;
  const uint32_t nt = mesh.num_tets();
  AuditResult result;
  try {
    // Ranks, and the order's own sanity.
    std::vector<uint32_t> rank(nt, kNoCell);
    for (size_t i = 0; i < order_tets.size(); ++i) {
      const uint32_t t = order_tets[i];
      if (t >= nt)
        return Status::Error("audit: order entry " + std::to_string(i) + " is tet " +
                             std::to_string(t) + " but " + mesh.source + " has " +
                             std::to_string(nt) + " tets");
      if (rank[t] != kNoCell)
        return Status::Error("audit: tet " + std::to_string(t) + " (input cell " +
                             std::to_string(mesh.tet_input[t]) +
                             ") is listed twice in the order (entries " + std::to_string(rank[t]) +
                             " and " + std::to_string(i) + ")");
      rank[t] = static_cast<uint32_t>(i);
    }
    const bool complete = order_tets.size() == nt;

    CameraFrame frame;
    Vec3 eye = rays.eye;
    uint64_t n = rays.sphere_rays;
    if (rays.camera) {
      if (!MakeCameraFrame(*rays.camera, frame))
        return Status::Error(
            "audit: unusable camera (eye equal to target, up parallel to the view direction, "
            "field of view outside (0, 180) degrees, or an empty image)");
      eye = rays.camera->eye;
      n = uint64_t(rays.camera->width) * rays.camera->height;
    }
    for (double x : eye)
      if (!std::isfinite(x)) return Status::Error("audit: the eye has a non-finite coordinate");
    result.rays = n;

    if (rays.stride == 0) return Status::Error("audit: the ray stride must be at least 1");
    const bool walk = rays.mode == AuditMode::kWalk;
    result.mode = rays.mode;
    result.stride = rays.camera ? rays.stride : 1;
    const uint32_t stride = result.stride;
    const uint32_t width = rays.camera ? rays.camera->width : 0,
                   height = rays.camera ? rays.camera->height : 0;
    // Sampled pixels: columns (s*i + s/2) clamped to the image, likewise rows.
    const uint64_t cols = rays.camera ? (uint64_t(width) + stride - 1) / stride : 0,
                   rows = rays.camera ? (uint64_t(height) + stride - 1) / stride : 0;
    auto sample_x = [&](uint64_t i) {
      return std::min<uint64_t>(i * stride + stride / 2, width - 1);
    };
    auto sample_y = [&](uint64_t j) {
      return std::min<uint64_t>(j * stride + stride / 2, height - 1);
    };
    result.rays = rays.camera ? cols * rows : n;

    // A scene for this eye: an idle one moved here, or a new one. The walk needs only the
    // boundary faces; the all-hits scene is leased on a walk's first unsure ray.
    Timer scene_timer;
    FaceScenePool& first_pool = walk ? *im.boundary_scenes : *im.scenes;
    Result<FaceScenePool::Lease> scene = first_pool.Acquire(eye);
    if (!scene.ok()) return scene.status();
    result.scene_ms = scene_timer.ms();
    std::mutex all_mu;
    std::optional<FaceScenePool::Lease> all_lease;
    std::atomic<const FaceScene*> all_scene{walk ? nullptr : &*scene.value()};
    std::string all_error;
    auto all_hits_scene = [&]() -> const FaceScene* {
      if (const FaceScene* sc = all_scene.load()) return sc;
      std::lock_guard<std::mutex> lock(all_mu);
      if (!all_lease && all_error.empty()) {
        Result<FaceScenePool::Lease> l = im.scenes->Acquire(eye);
        if (!l.ok()) {
          all_error = l.message();
          return nullptr;
        }
        all_lease.emplace(std::move(l).value());
        all_scene = &**all_lease;
      }
      return all_scene.load();
    };

    const EyeLocation where = im.Locate(eye);
    result.eye_cells = static_cast<uint32_t>(where.cells.size());
    const float backoff = static_cast<float>(1e-6 * im.diagonal);
    const RayContext rc{&mesh, &im.faces, eye, &where, double(backoff), im.walk_tets.data()};
    static std::atomic<uint64_t> runs{0};
    const uint64_t run_id = ++runs;  // tells the walk's per-thread CellGeomCache apart

    std::unique_ptr<std::atomic<uint8_t>[]> missing;
    if (!complete) missing.reset(new std::atomic<uint8_t>[nt]());
    if (rays.keep_per_ray) result.per_ray.resize(n);
    std::atomic<uint64_t> hit{0}, violating{0}, pairs{0}, ambiguous{0}, walked_total{0},
        face_hits{0}, fallback_total{0}, walked_cells_total{0}, packet_cells_total{0};
    std::atomic<bool> overflow{false}, scene_failed{false};
    std::mutex examples_mu;

    // Rays go in batches of up to 16: with a camera a 4 x 4 tile of (sampled) pixels,
    // traced as one Embree packet (about twice as fast as single rays for coherent rays);
    // sphere rays (16 consecutive, not coherent) one by one. A walk's unsure rays are
    // re-traced with the batch exactly as the all-hits mode traces it, so they get its
    // verdict bit for bit.
    const uint64_t tiles_x = rays.camera ? (cols + 3) / 4 : 0;
    const uint64_t tiles_y = rays.camera ? (rows + 3) / 4 : 0;
    const uint64_t batches = rays.camera ? tiles_x * tiles_y : (n + 15) / 16;
    // Tiles in blocks of 8 x 8 (row-major inside and between blocks): consecutive tiles,
    // which one thread walks in a row, then see mostly the same cells, so the walk finds
    // them in its CellGeomCache. Any order gives the same verdicts.
    std::vector<uint64_t> tile_order;
    if (rays.camera) {
      tile_order.reserve(batches);
      for (uint64_t by = 0; by < tiles_y; by += 8)
        for (uint64_t bx = 0; bx < tiles_x; bx += 8)
          for (uint64_t ty = by; ty < std::min(by + 8, tiles_y); ++ty)
            for (uint64_t tx = bx; tx < std::min(bx + 8, tiles_x); ++tx)
              tile_order.push_back(ty * tiles_x + tx);
    }
    ParallelForChunks<uint64_t>(0, batches, 4, [&](uint64_t lo, uint64_t hi) {
      RayScratch s, lanes[16];
      thread_local CellGeomCache cache;
      std::vector<uint32_t> hit_faces[16];
      std::vector<uint32_t>* hit_lists[16];
      for (int k = 0; k < 16; ++k) hit_lists[k] = &hit_faces[k];
      uint64_t c_hit = 0, c_violating = 0, c_pairs = 0, c_ambiguous = 0, c_walked = 0, c_faces = 0,
               c_fallback = 0, c_cells = 0, c_packet = 0;
      std::vector<AuditExample> local_examples;
      auto collect = [&](const FaceScene& sc, int m, const float(*org)[3], const float(*dir)[3]) {
        for (int k = 0; k < m; ++k) hit_faces[k].clear();
        bool collected = true;
        if (rays.camera) {
          collected = sc.CollectHits16(m, org, dir, hit_lists);
        } else {
          for (int k = 0; k < m; ++k) collected &= sc.CollectHits(org[k], dir[k], hit_lists[k]);
        }
        if (!collected) overflow = true;
        for (int k = 0; k < m; ++k) c_faces += hit_faces[k].size();
        return collected;
      };
      // The verdict of ray i from its cells (or ambiguous, with the all-hits candidates).
      auto score = [&](uint64_t i, const std::vector<uint32_t>& cells, bool is_ambiguous,
                       bool any_hit) {
        RayOutcome out;
        if (is_ambiguous) {
          out.verdict = RayVerdict::kAmbiguous;
          ++c_ambiguous;
          c_hit += any_hit || !where.cells.empty();
        } else {
          out.cells = static_cast<uint32_t>(cells.size());
          c_hit += !cells.empty();
          uint32_t prev = kNoCell;  // nearest present cell so far
          for (uint32_t cell : cells) {
            if (rank[cell] == kNoCell) {
              if (missing) missing[cell].store(1, std::memory_order_relaxed);
              continue;
            }
            if (prev != kNoCell && rank[cell] > rank[prev]) {
              if (out.violating_pairs == 0) {
                AuditExample e;
                e.ray = i;
                if (rays.camera) e.pixel_x = int64_t(i % width), e.pixel_y = int64_t(i / width);
                e.farther_tet = cell, e.nearer_tet = prev;
                e.farther_cell = mesh.tet_input[cell], e.nearer_cell = mesh.tet_input[prev];
                e.farther_rank = rank[cell], e.nearer_rank = rank[prev];
                local_examples.push_back(e);
                KeepLowest(local_examples, 4 * kMaxExamples);  // bounded memory
              }
              ++out.violating_pairs;
            }
            prev = cell;
          }
          out.verdict = cells.empty()
                            ? RayVerdict::kMiss
                            : (out.violating_pairs ? RayVerdict::kViolating : RayVerdict::kClean);
          c_violating += out.violating_pairs > 0;
          c_pairs += out.violating_pairs;
        }
        if (rays.keep_per_ray) result.per_ray[i] = out;
      };
      for (uint64_t batch = lo; batch < hi; ++batch) {
        uint64_t ids[16];
        Vec3 dirs[16];
        float org[16][3], dir[16][3];
        int m = 0;
        if (rays.camera) {
          const uint64_t tile = tile_order[batch];
          const uint64_t i0 = tile % tiles_x * 4, j0 = tile / tiles_x * 4;
          for (uint64_t j = j0; j < std::min<uint64_t>(j0 + 4, rows); ++j)
            for (uint64_t i = i0; i < std::min<uint64_t>(i0 + 4, cols); ++i) {
              const uint64_t x = sample_x(i), y = sample_y(j);
              ids[m] = y * width + x;
              dirs[m++] = frame.Direction(double(x) + 0.5, double(y) + 0.5, width, height);
            }
        } else {
          for (uint64_t i = batch * 16; i < std::min<uint64_t>(batch * 16 + 16, n); ++i) {
            ids[m] = i;
            dirs[m++] = SphereRayDirection(i, n);
          }
        }
        // Float rays start a little behind the eye, so faces through the eye are met.
        for (int k = 0; k < m; ++k) {
          const double dn = Length(dirs[k]);
          for (int j = 0; j < 3; ++j) {
            dir[k][j] = static_cast<float>(dirs[k][j]);
            org[k][j] = static_cast<float>(-backoff * dirs[k][j] / dn);
          }
        }
        if (!collect(*scene.value(), m, org, dir)) return;

        bool unsure[16] = {};
        bool any_unsure = !walk;
        if (walk) {
          // Checked per batch: a nested wait (the all-hits scene's build) may have run
          // another Run's rays on this thread.
          if (cache.run != run_id) cache.Reset(run_id);
          RayWalk walks[16];
          WalkTrace states[16];
          for (int k = 0; k < m; ++k) {
            states[k] = walks[k].Begin(rc, dirs[k], hit_faces[k], &lanes[k]);
            if (!rays.camera)  // sphere rays are not coherent: one by one
              while (states[k] == WalkTrace::kWalking)
                states[k] = walks[k].Step(rc, cache, &c_cells);
          }
          if (rays.camera) WalkPacket(rc, cache, m, walks, states, &c_cells, &c_packet);
          for (int k = 0; k < m; ++k) {
            if (states[k] == WalkTrace::kOk) {
              c_walked += !lanes[k].cells.empty();
              score(ids[k], lanes[k].cells, false, false);
            } else {
              unsure[k] = any_unsure = true;
              ++c_fallback;
            }
          }
        }
        if (!any_unsure) continue;
        if (walk) {
          const FaceScene* all = all_hits_scene();
          if (!all) {
            scene_failed = true;
            return;
          }
          if (!collect(*all, m, org, dir)) return;
        }
        for (int k = 0; k < m; ++k) {
          if (walk && !unsure[k]) continue;
          bool walked = false;
          const Trace tr = TraceCells(rc, dirs[k], hit_faces[k], s, &walked);
          c_walked += walked;
          score(ids[k], s.cells, tr == Trace::kAmbiguous, !hit_faces[k].empty());
        }
      }
      hit += c_hit, violating += c_violating, pairs += c_pairs, ambiguous += c_ambiguous;
      walked_total += c_walked, face_hits += c_faces, fallback_total += c_fallback;
      walked_cells_total += c_cells, packet_cells_total += c_packet;
      KeepLowest(local_examples, 0);
      if (!local_examples.empty()) {
        std::lock_guard<std::mutex> lock(examples_mu);
        result.examples.insert(result.examples.end(), local_examples.begin(), local_examples.end());
      }
    });
    if (scene_failed) return Status::Error(all_error);
    if (overflow) throw std::bad_alloc();

    // Deterministic examples: each chunk kept its lowest rays, so the lowest overall are here.
    KeepLowest(result.examples, 0);
    result.rays_hit = hit, result.violating_rays = violating, result.violating_pairs = pairs;
    result.ambiguous_rays = ambiguous, result.walked_rays = walked_total,
    result.face_hits = face_hits;
    result.fallback_rays = fallback_total, result.walked_cells = walked_cells_total;
    result.packet_cells = packet_cells_total;
    if (missing) {
      for (uint32_t t = 0; t < nt; ++t)
        if (missing[t].load(std::memory_order_relaxed)) {
          ++result.missing_cells;
          result.missing_examples.push_back(mesh.tet_input[t]);
        }
      std::sort(result.missing_examples.begin(), result.missing_examples.end());
      if (result.missing_examples.size() > kMaxExamples)
        result.missing_examples.resize(kMaxExamples);
    }
  } catch (const std::bad_alloc&) {
    return Status::Error("audit of " + mesh.source + ": out of memory");
  }
  result.audit_ms = timer.ms();
  return result;
}

}  // namespace xmpvo

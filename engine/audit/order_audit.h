// SPDX-License-Identifier: Apache-2.0
// OrderAudit: proves a visibility order right or wrong by ray casting, independently of
// how the order was made (it shares nothing with engine/sort/ beyond the mesh itself).
//
// An order lists cells back to front. Along every ray from the eye, the cells the ray
// passes through, nearest first, must have decreasing ranks: each farther cell comes
// EARLIER in the order than the cell in front of it. The audit casts rays from the eye
// (the pixel centres of a camera, or N directions spread evenly over the sphere with a
// Fibonacci lattice), finds the full sequence of cells along each ray, including the cell
// that contains the eye and cells beyond voids, and checks every consecutive pair.
//
// How a ray's cells are found (AuditMode::kAllHits, the cross-check):
//  * Embree (face_scene.h) collects every face the float ray hits: candidates only.
//  * Each candidate is re-decided in double precision with the eye as origin: the three
//    edge functions W = d . (a x b) of its edges (computed identically, up to an exact sign
//    flip, for every face sharing that edge, so the decisions are watertight) and
//    t = det[a, b, c] / (d . n). A candidate clearly outside its triangle or behind the
//    eye is dropped; t's sign near 0 is settled by the exact Orient3d.
//  * The ray starts in the cell containing the eye, found by exact point location (Orient3d)
//    once per Run. With the eye on faces, edges or vertices, it is the one of those cells
//    that the ray enters (d points inward across every face through the eye); faces
//    through the eye are never counted as crossings.
//  * The crossings, sorted by t, must form a chain: each one leaves the cell the previous
//    one entered, the first leaves the start cell and the last enters nothing. Where
//    Embree's float test missed a face near an edge, the gap is filled by walking the mesh
//    in double precision (exit face of the current cell, or entry faces backwards from a
//    cell reached from a void); `walked_rays` counts the rays that needed it.
//
// AuditMode::kWalk (the default) finds the same cells with less work: Embree collects only
// the BOUNDARY faces the ray hits (a scene of boundary faces alone), and the ray walks the
// mesh from cell to cell through shared faces in between, deciding each cell's faces with
// the very function the all-hits mode uses (the six edge functions of a cell computed once,
// bit for bit the values the per-face test computes). What does not depend on the ray (the
// cross products p_i x p_j of a cell's eye-relative vertices, so that an edge function is
// one dot product, and per face det[a, b, c] with its exact sign, |n|^2 and max |v|^2) is
// computed once per cell and eye and kept in a small per-thread cache that the neighbouring
// rays of a tile share; the decisions are the same arithmetic on the same values, so the
// same bits. The rays of a camera tile walk as a packet: each cell's decisions for the rays
// inside it are computed together in SIMD lanes, the same expressions in the same order,
// so again the same bits (rays that part, at an edge or a void, go on in their own cells).
// A ray whose walk meets anything
// near a decision threshold (an edge function within 64x its ambiguity margin, a boundary
// face within float error of an edge or of grazing, crossings out of t order, a boundary
// face Embree did not report) is re-decided by the all-hits path, on the same Embree packet,
// so its verdict is the all-hits verdict by construction; `fallback_rays` counts them. The
// verdicts (violating, ambiguous, missing, examples) are therefore those of kAllHits; the
// tests compare the two modes ray by ray. `face_hits` and `walked_rays` describe the work
// of the mode that ran.
//
// Cost (kAllHits): Create pairs the faces and builds the Embree scene; a Run traces the
// camera's rays, and moving the scene to a new eye (a refit) is a small part of it
// (figures: docs/design-notes.md).
//
// Ambiguous rays (counted, never reported as violations): a ray is ambiguous when
//  * a crossing's barycentric coordinate lies within kEdgeEps (relative) plus the bound of
//    the double rounding error of 0: the ray grazes an edge or vertex, where the sequence
//    of cells is not defined (it touches cells with zero length);
//  * it runs nearly in a face's plane (|cos| of the angle to the normal below kGrazeCos);
//  * the eye lies on a face (or edge, or vertex) and the ray runs nearly in that face's plane;
//  * the chain cannot be completed by walking. (Crossings within a relative 1e-12 in t,
//    such as the coincident faces of a non-conforming crack, are first put in the order
//    that continues the chain.)
// With these thresholds ambiguous rays are a tiny fraction (they are counted; tests check
// they stay under 1%).
//
// Cells met along a ray but absent from the order are `missing_cells` (each counted once);
// pairs are checked between the consecutive cells that are present.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

inline constexpr double kEdgeEps = 1e-10;  // barycentric margin around edges
inline constexpr double kGrazeCos = 1e-9;  // |cos| below which a ray runs along a face

enum class AuditMode : uint8_t {
  kWalk,     // boundary faces from Embree, the mesh walked in between (default)
  kAllHits,  // every face hit collected by Embree, gaps walked (the cross-check)
};

// The rays of one audit. With a camera, one ray through the centre of each pixel,
// ray index y * width + x, from camera->eye (`eye` is then ignored); with stride s > 1
// only the pixels (s*i + s/2, s*j + s/2) (clamped to the image), one per s x s block: a
// subset of the stride-1 rays, keeping their indices. Otherwise `sphere_rays` directions
// from `eye` on a Fibonacci sphere (ray i has z = 1 - (2i+1)/N).
struct AuditRays {
  Vec3 eye{0, 0, 0};
  std::optional<Camera> camera;
  uint64_t sphere_rays = 100000;
  uint32_t stride = 1;                // with a camera: one ray per stride x stride pixels
  AuditMode mode = AuditMode::kWalk;  // same verdicts either way
  bool keep_per_ray = false;          // fill AuditResult::per_ray

  static AuditRays ForCamera(const Camera& c) {
    AuditRays r;
    r.eye = c.eye;
    r.camera = c;
    return r;
  }
  static AuditRays Sphere(const Vec3& eye, uint64_t n) {
    AuditRays r;
    r.eye = eye;
    r.sphere_rays = n;
    return r;
  }
};

// "walk" or "all-hits"; the error lists both.
Result<AuditMode> ParseAuditMode(const std::string& name);

// Direction of sphere ray i of n: the Fibonacci lattice, z = 1 - (2i+1)/n and azimuth
// i * pi * (3 - sqrt 5). Unit length.
Vec3 SphereRayDirection(uint64_t i, uint64_t n);

enum class RayVerdict : uint8_t { kMiss, kClean, kViolating, kAmbiguous };

struct RayOutcome {
  RayVerdict verdict = RayVerdict::kMiss;
  uint32_t cells = 0;            // cells along the ray (0 when ambiguous)
  uint32_t violating_pairs = 0;  // consecutive pairs in the wrong order
};

// One wrong pair: along ray `ray`, `nearer` is in front of `farther` but the order puts
// `farther` later (farther_rank > nearer_rank). Cells as input indices (tets too).
struct AuditExample {
  uint64_t ray = 0;
  int64_t pixel_x = -1, pixel_y = -1;  // with a camera
  uint32_t farther_cell = 0, nearer_cell = 0;
  uint32_t farther_tet = 0, nearer_tet = 0;
  uint32_t farther_rank = 0, nearer_rank = 0;
};

struct AuditResult {
  uint64_t rays = 0;
  uint64_t rays_hit = 0;         // rays that meet at least one cell
  uint64_t violating_rays = 0;   // non-ambiguous rays with at least one wrong pair
  uint64_t violating_pairs = 0;  // wrong consecutive pairs, summed over rays
  uint64_t ambiguous_rays = 0;
  uint64_t walked_rays = 0;    // rays whose chain was completed by walking the mesh
                               // (kWalk: every ray that met a cell)
  uint64_t face_hits = 0;      // candidate hits reported by Embree
  uint64_t fallback_rays = 0;  // kWalk: rays re-decided with all hits
  uint64_t walked_cells = 0;   // kWalk: cells entered by walking
  uint64_t packet_cells = 0;   // kWalk, camera rays: of those, decided in a packet's SIMD lanes
  AuditMode mode = AuditMode::kWalk;
  uint32_t stride = 1;
  uint32_t missing_cells = 0;              // cells met by some ray but absent from the order
  std::vector<uint32_t> missing_examples;  // up to 5, smallest input indices
  uint32_t eye_cells = 0;                  // cells whose closed tet contains the eye
  std::vector<AuditExample> examples;      // up to 5, lowest ray indices, nearest pair per ray
  double scene_ms = 0;                     // moving the scene to the eye, included in audit_ms
  double audit_ms = 0;                     // the whole Run
  std::vector<RayOutcome> per_ray;         // when AuditRays::keep_per_ray, indexed by ray
                                           // (pixels a stride skips stay kMiss)
};

class OrderAudit {
 public:
  // Builds the face list and a first Embree scene. `mesh` must outlive the audit. Fails on
  // a non-manifold mesh or an Embree error.
  static Result<OrderAudit> Create(const TetMesh& mesh);

  // Audits `order_tets` (tet indices, back to front; each at most once, some may be
  // missing) for `rays`. Thread-safe: concurrent calls (different eyes) each take their
  // own scene from a pool, built on first need and then re-used with a refit. Fails on a
  // bad order (index out of range or repeated), an unusable camera, a stride of 0 or an
  // Embree error.
  Result<AuditResult> Run(const std::vector<uint32_t>& order_tets, const AuditRays& rays) const;

  double build_ms() const;  // face pairing and the first scene build, for reports
  const TetMesh& mesh() const;

  OrderAudit(OrderAudit&&) noexcept;
  OrderAudit& operator=(OrderAudit&&) noexcept;
  ~OrderAudit();

 private:
  struct Impl;
  explicit OrderAudit(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
// The keys every embedded scene takes (degenerate, duplicate, scale, offset): bad data and
// awkward coordinates made on purpose, for the stability suite and for tests. They act on
// the built mesh, so every scene keeps its exact geometry when none is given.
#include <algorithm>
#include <cstdio>
#include <string>

#include "engine/geometry/predicates.h"
#include "engine/scene/scene_builders.h"

namespace xmpvo::scene_internal {
namespace {

std::string Num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

// Copies vertex `v` (position and every field value) to the end; returns the copy's index.
uint32_t CopyVertex(RawMesh* mesh, uint64_t v, const double* position) {
  const uint64_t copy = mesh->num_vertices();
  XMPVO_CHECK_LT(copy, uint64_t{kNoCell});
  for (int k = 0; k < 3; ++k) mesh->positions.push_back(position[k]);
  for (ScalarField& f : mesh->fields) f.values.push_back(f.values[v]);
  return static_cast<uint32_t>(copy);
}

// Zero-volume cells on existing tets: even ones repeat a vertex (a, b, c, c), odd ones add
// the midpoint e of edge ab as a fourth vertex (a, b, c, e), four distinct coplanar points,
// when the midpoint is exactly on the edge (Orient3d decides; with integer or
// half-integer coordinates it always is), else they repeat a vertex too.
void AddDegenerateCells(const SceneArgs& args, RawMesh* mesh) {
  const uint64_t nt = mesh->num_tets();
  if (nt == 0) args.Fail("degenerate=" + std::to_string(args.degenerate) + " needs cells");
  Rng rng(args.seed ^ 0xD15EA5Eull);
  for (uint64_t i = 0; i < args.degenerate; ++i) {
    const uint64_t t = rng.Below(nt);
    uint32_t q[4];
    for (int k = 0; k < 4; ++k) q[k] = mesh->tets[4 * t + k];
    uint32_t cell[4] = {q[0], q[1], q[2], q[2]};
    if (i % 2 == 1) {
      const double* a = &mesh->positions[3 * size_t{q[0]}];
      const double* b = &mesh->positions[3 * size_t{q[1]}];
      const double* c = &mesh->positions[3 * size_t{q[2]}];
      const double e[3] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
      if (Orient3d(a, b, c, e) == 0) cell[3] = CopyVertex(mesh, q[0], e);
    }
    mesh->tets.insert(mesh->tets.end(), cell, cell + 4);
  }
  mesh->notes.push_back("degenerate: " + std::to_string(args.degenerate) +
                        " zero-volume cells appended after the " + std::to_string(nt) + " tets");
}

// unused: every vertex gets an unreferenced copy. crack: every vertex is copied and the
// tets whose centroid lies beyond the middle of the bounding box in x use the copies, so
// each face between the two halves becomes two coincident boundary facets.
void DuplicateVertices(const SceneArgs& args, RawMesh* mesh) {
  const uint64_t nv = mesh->num_vertices();
  double lo = 0, hi = 0;
  for (uint64_t v = 0; v < nv; ++v) {
    const double x = mesh->positions[3 * v];
    lo = v == 0 ? x : std::min(lo, x), hi = v == 0 ? x : std::max(hi, x);
  }
  mesh->positions.reserve(6 * nv);
  for (uint64_t v = 0; v < nv; ++v) {
    const double p[3] = {mesh->positions[3 * v], mesh->positions[3 * v + 1],
                         mesh->positions[3 * v + 2]};
    CopyVertex(mesh, v, p);
  }
  if (args.duplicate == "unused") {
    mesh->notes.push_back("duplicate=unused: " + std::to_string(nv) +
                          " unreferenced vertex copies appended");
    return;
  }
  const double mid = 0.5 * (lo + hi);
  uint64_t moved = 0;
  for (uint64_t t = 0; t < mesh->num_tets(); ++t) {
    uint32_t* q = &mesh->tets[4 * t];
    double x = 0;
    for (int k = 0; k < 4; ++k) x += 0.25 * mesh->positions[3 * size_t{q[k]}];
    if (x <= mid) continue;
    for (int k = 0; k < 4; ++k) q[k] = static_cast<uint32_t>(q[k] + nv);
    ++moved;
  }
  mesh->notes.push_back("duplicate=crack: " + std::to_string(moved) +
                        " tets beyond x = " + Num(mid) + " use vertex copies");
}

}  // namespace

void ApplySceneOptions(const SceneArgs& args, RawMesh* mesh) {
  if (args.degenerate > 0) AddDegenerateCells(args, mesh);
  if (!args.duplicate.empty()) DuplicateVertices(args, mesh);
  if (args.scale != 1 || args.offset != 0) {
    for (double& p : mesh->positions) p = p * args.scale + args.offset;
    mesh->notes.push_back("coordinates scaled by " + Num(args.scale) + " and offset by " +
                          Num(args.offset));
  }
}

}  // namespace xmpvo::scene_internal

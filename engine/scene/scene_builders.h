// SPDX-License-Identifier: Apache-2.0
// Private to engine/scene: what the scene builders share. Each scene lives in its own
// NAME_scene.cpp; scene.cpp parses the spec, picks the builder and catches SceneError once.
//
// Most scenes are cut from structured grids: an nx x ny x nz grid of cubes, each split into
// the 6 Kuhn (Freudenthal) tets around its main diagonal, corner 0 -> corner 7. Every face
// diagonal then runs from the face's lowest-index corner to its highest, so neighbouring
// cubes agree on it and any subset of the tets is conforming.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/check.h"
#include "engine/util/parallel.h"

namespace xmpvo::scene_internal {

// Thrown by builders for a spec they cannot honour; the message is complete
// ("builtin:SPEC: what"). MakeScene turns it into a Status.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The parsed spec as a builder sees it.
struct SceneArgs {
  std::string source;  // "builtin:" + spec, the prefix of every message
  uint64_t cells = 0;  // target tet count (the scene's default when not given)
  uint64_t seed = 0;
  std::vector<std::pair<std::string, std::string>> extra;  // scene-specific key=value
  // Keys every scene takes, applied to the built mesh by ApplySceneOptions in this order:
  // degenerate cells added, vertices duplicated, then p -> p * scale + offset.
  uint64_t degenerate = 0;  // zero-volume cells appended (FinishMesh keeps them out)
  std::string duplicate;    // "", "unused" or "crack"
  double scale = 1, offset = 0;

  // Typed scene-specific values; absent keys give `def`, bad or out-of-range ones throw.
  int64_t Int(std::string_view key, int64_t def, int64_t lo, int64_t hi) const;
  double Real(std::string_view key, double def, double lo, double hi) const;
  bool Has(std::string_view key) const;
  [[noreturn]] void Fail(const std::string& what) const { throw SceneError(source + ": " + what); }
};

// splitmix64: tiny, fast, and the same sequence on every machine and standard library
// (std:: distributions are not).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  uint64_t Below(uint64_t n) { return Next() % n; }  // bias is negligible for small n

 private:
  uint64_t state_;
};

// The builders. Each fills positions, tets (positively oriented) and a "scalar" field.
RawMesh BuildBox(const SceneArgs& args);
RawMesh BuildCheese(const SceneArgs& args);
RawMesh BuildIslands(const SceneArgs& args);
RawMesh BuildRings(const SceneArgs& args);
RawMesh BuildGraded(const SceneArgs& args);
RawMesh BuildCycle(const SceneArgs& args);
RawMesh BuildSlivers(const SceneArgs& args);
RawMesh BuildIntersecting(const SceneArgs& args);

// The common keys of `args` applied to a built mesh (see SceneArgs); fields are extended
// to new vertices. Nothing changes when none is given.
void ApplySceneOptions(const SceneArgs& args, RawMesh* mesh);

// Picks an n x n x m grid, m >= n - 1, whose 6 n^2 m tets come closest to `tets`.
void ChooseBoxGrid(double tets, int* n, int* m);

// A smooth field with several bumps over the unit cube: four Gaussians and a sine product.
double BlobField(double x, double y, double z);

// Adds field `name` with value f(x, y, z) at every vertex.
template <class F>
void AddField(RawMesh* mesh, std::string name, const F& f) {
  const uint64_t nv = mesh->num_vertices();
  ScalarField field{std::move(name), std::vector<float>(nv)};
  const double* p = mesh->positions.data();
  ParallelFor<uint64_t>(0, nv, 4096, [&](uint64_t v) {
    field.values[v] = static_cast<float>(f(p[3 * v], p[3 * v + 1], p[3 * v + 2]));
  });
  mesh->fields.push_back(std::move(field));
}

// Adds "scalar" = BlobField of the position normalized per axis to the mesh's bounding box.
void AddBlobField(RawMesh* mesh);

// A structured grid of cubes to split into Kuhn tets.
struct KuhnGrid {
  int nx = 0, ny = 0, nz = 0;  // cubes per axis
  // Vertex row ny is vertex row 0 (the angle of a swept ring); needs ny >= 3.
  bool periodic_y = false;
  // Cubes in the lower half (i < nx/2, k < nz/2) use the Kuhn split mirrored in that axis,
  // so the diagonals of a square cross-section all point away from its centre. Mirror
  // images agree on the mirror plane, so this stays conforming. Needs nx (nz) even.
  bool mirror_x = false, mirror_z = false;

  uint64_t vx() const { return static_cast<uint64_t>(nx) + 1; }
  uint64_t vy() const { return static_cast<uint64_t>(ny) + (periodic_y ? 0 : 1); }
  uint64_t vz() const { return static_cast<uint64_t>(nz) + 1; }
};

namespace kuhn {
// Corners of the 6 tets of a unit cube (corner bit 1 = +x, 2 = +y, 4 = +z): the monotone
// paths 0 -> e_a -> e_a + e_b -> 7, one per axis permutation (a, b, c).
inline constexpr uint8_t kTet[6][4] = {{0, 1, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7},
                                       {0, 1, 5, 7}, {0, 4, 6, 7}, {0, 2, 3, 7}};
// det[p1-p0, p2-p0, p3-p0] is the sign of the permutation: the last three are odd.
inline constexpr bool kOdd[6] = {false, false, false, true, true, true};
// Bit t set when corner c belongs to tet t.
inline constexpr std::array<uint8_t, 8> CornerMasks() {
  std::array<uint8_t, 8> m{};
  for (int t = 0; t < 6; ++t)
    for (int q = 0; q < 4; ++q) m[kTet[t][q]] = static_cast<uint8_t>(m[kTet[t][q]] | (1 << t));
  return m;
}
inline constexpr std::array<uint8_t, 8> kCornerMask = CornerMasks();
}  // namespace kuhn

// Appends the Kuhn tets of `g` whose centroid (x, y, z) passes keep(x, y, z), and just the
// vertices they use, numbered compactly after those already in `mesh`. pos(i, j, k, p)
// writes the position of grid vertex (i, j, k) to p[0..2]; positions must keep every
// cube's orientation (an orientation-preserving map of the index grid), so the tets come
// out positive. Parallel over z slabs; the output order does not depend on thread count.
// Memory: the output plus 29 bytes per grid vertex.
template <class Pos, class Keep>
void AppendKuhnGrid(const KuhnGrid& g, const Pos& pos, const Keep& keep, RawMesh* mesh) {
  XMPVO_CHECK(g.nx >= 1 && g.ny >= 1 && g.nz >= 1);
  XMPVO_CHECK(!g.periodic_y || g.ny >= 3);
  XMPVO_CHECK(!g.mirror_x || g.nx % 2 == 0);
  XMPVO_CHECK(!g.mirror_z || g.nz % 2 == 0);
  const uint64_t vx = g.vx(), vy = g.vy(), vz = g.vz();
  const uint64_t nx = g.nx, ny = g.ny, nz = g.nz;
  auto vid = [&](uint64_t i, uint64_t j, uint64_t k) { return (k * vy + j) * vx + i; };
  auto cube = [&](uint64_t i, uint64_t j, uint64_t k) { return (k * ny + j) * nx + i; };
  auto flip = [&](uint64_t i, uint64_t k) {
    return ((g.mirror_x && 2 * i < nx) ? 1 : 0) | ((g.mirror_z && 2 * k < nz) ? 4 : 0);
  };
  // The 8 corner vertex ids of cube (i, j, k), by corner bits.
  auto corners = [&](uint64_t i, uint64_t j, uint64_t k, uint64_t* v) {
    const uint64_t j1 = (g.periodic_y && j + 1 == ny) ? 0 : j + 1;
    for (int c = 0; c < 8; ++c) v[c] = vid(i + (c & 1), (c & 2) ? j1 : j, k + ((c >> 2) & 1));
  };

  std::vector<double> grid_pos(3 * vx * vy * vz);
  ParallelFor<uint64_t>(0, vz, 1, [&](uint64_t k) {
    for (uint64_t j = 0; j < vy; ++j)
      for (uint64_t i = 0; i < vx; ++i) pos(i, j, k, &grid_pos[3 * vid(i, j, k)]);
  });

  // Which of each cube's 6 tets to keep, and how many per slab.
  std::vector<uint8_t> mask(nx * ny * nz);
  std::vector<uint64_t> slab_tets(nz + 1, 0);
  ParallelFor<uint64_t>(0, nz, 1, [&](uint64_t k) {
    uint64_t count = 0, v[8];
    for (uint64_t j = 0; j < ny; ++j)
      for (uint64_t i = 0; i < nx; ++i) {
        corners(i, j, k, v);
        const int f = flip(i, k);
        uint8_t m = 0;
        for (int t = 0; t < 6; ++t) {
          double c[3] = {0, 0, 0};
          for (int q = 0; q < 4; ++q) {
            const double* p = &grid_pos[3 * v[kuhn::kTet[t][q] ^ f]];
            c[0] += p[0], c[1] += p[1], c[2] += p[2];
          }
          if (keep(0.25 * c[0], 0.25 * c[1], 0.25 * c[2])) m = static_cast<uint8_t>(m | (1 << t));
        }
        mask[cube(i, j, k)] = m;
        count += static_cast<uint64_t>(std::popcount(m));
      }
    slab_tets[k + 1] = count;
  });
  for (uint64_t k = 0; k < nz; ++k) slab_tets[k + 1] += slab_tets[k];

  // A vertex is used when a kept tet of one of its (up to 8) cubes has it as a corner.
  std::vector<uint32_t> remap(vx * vy * vz, kNoCell);
  std::vector<uint64_t> slab_verts(vz + 1, 0);
  ParallelFor<uint64_t>(0, vz, 1, [&](uint64_t k) {
    uint64_t count = 0;
    for (uint64_t j = 0; j < vy; ++j)
      for (uint64_t i = 0; i < vx; ++i) {
        bool used = false;
        for (int c = 0; c < 8 && !used; ++c) {
          const uint64_t dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
          if (i < dx || k < dz || i - dx >= nx || k - dz >= nz) continue;
          uint64_t cj;
          if (g.periodic_y) {
            cj = (j + ny - dy) % ny;
          } else {
            if (j < dy || j - dy >= ny) continue;
            cj = j - dy;
          }
          const int f = flip(i - dx, k - dz);
          used = (mask[cube(i - dx, cj, k - dz)] & kuhn::kCornerMask[c ^ f]) != 0;
        }
        if (used) remap[vid(i, j, k)] = static_cast<uint32_t>(count++);
      }
    slab_verts[k + 1] = count;
  });
  for (uint64_t k = 0; k < vz; ++k) slab_verts[k + 1] += slab_verts[k];

  const uint64_t base_v = mesh->num_vertices(), base_t = mesh->num_tets();
  XMPVO_CHECK_LE(base_v + slab_verts[vz], uint64_t{kNoCell});
  mesh->positions.resize(3 * (base_v + slab_verts[vz]));
  mesh->tets.resize(4 * (base_t + slab_tets[nz]));
  ParallelFor<uint64_t>(0, vz, 1, [&](uint64_t k) {
    const uint64_t off = base_v + slab_verts[k];
    for (uint64_t j = 0; j < vy; ++j)
      for (uint64_t i = 0; i < vx; ++i) {
        uint32_t& r = remap[vid(i, j, k)];
        if (r == kNoCell) continue;
        r = static_cast<uint32_t>(r + off);
        for (int a = 0; a < 3; ++a) mesh->positions[3 * r + a] = grid_pos[3 * vid(i, j, k) + a];
      }
  });
  ParallelFor<uint64_t>(0, nz, 1, [&](uint64_t k) {
    uint32_t* out = &mesh->tets[4 * (base_t + slab_tets[k])];
    uint64_t v[8];
    for (uint64_t j = 0; j < ny; ++j)
      for (uint64_t i = 0; i < nx; ++i) {
        const uint8_t m = mask[cube(i, j, k)];
        if (m == 0) continue;
        corners(i, j, k, v);
        const int f = flip(i, k);
        const bool flip_odd = (std::popcount(static_cast<unsigned>(f)) & 1) != 0;
        for (int t = 0; t < 6; ++t) {
          if (!(m & (1 << t))) continue;
          uint32_t w[4];
          for (int q = 0; q < 4; ++q) w[q] = remap[v[kuhn::kTet[t][q] ^ f]];
          // Each mirrored axis reverses orientation, as does an odd permutation.
          if (kuhn::kOdd[t] != flip_odd) std::swap(w[1], w[2]);
          for (int q = 0; q < 4; ++q) *out++ = w[q];
        }
      }
  });
}

}  // namespace xmpvo::scene_internal

// SPDX-License-Identifier: Apache-2.0
#include "engine/scene/scene.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <new>
#include <stdexcept>

#include "engine/scene/scene_builders.h"

namespace xmpvo {
namespace scene_internal {
namespace {

constexpr uint64_t kMaxCells = 64000000;  // ~1 GiB of tets alone

struct SceneEntry {
  SceneInfo info;
  uint64_t default_cells;
  uint64_t min_cells;
  std::vector<std::string> keys;  // scene-specific, after cells and seed
  RawMesh (*build)(const SceneArgs&);
};

const std::vector<SceneEntry>& Registry() {
  static const std::vector<SceneEntry> registry = {
      {{"box",
        "convex n x n x m box of unit cubes, 6 Kuhn tets each, integer vertex coordinates "
        "0..n (the tetrahedralized rectilinear grid). Keys: cells (default 100k), seed "
        "(unused)."},
       100000,
       1000,
       {},
       BuildBox},
      {{"cheese",
        "box of unit cubes with closed spherical cavities at seeded positions and radii: "
        "interior voids, disjoint, solid connected. Keys: cells (default 100k), seed, holes "
        "(default 8, or 1 when cells is too small for 8)."},
       100000,
       1000,
       {"holes"},
       BuildCheese},
      {{"islands",
        "well separated, seeded, randomly rotated ellipsoids: disconnected blobs. Keys: cells "
        "(default 100k), seed, islands (default 5; needs cells >= 150 per island)."},
       100000,
       1000,
       {"islands"},
       BuildIslands},
      {{"rings",
        "chain of interlocked solid tori (link radius 7, tube radius 1, tubes over 2 tube radii "
        "apart), each a swept grid (angle x mapped square cross-section): nonconvex, "
        "disconnected. Keys: cells (default 100k), seed (unused), rings (default 3, 2..64)."},
       100000,
       1000,
       {"rings"},
       BuildRings},
      {{"graded",
        "box graded per axis toward its centre (largest to smallest cell width `ratio`, "
        "default 50) around a small central spherical cavity: nonconvex, the finest cells "
        "and all non-hull boundary facets clustered at the cavity. Keys: cells (default "
        "100k), seed (unused), ratio (1..1000)."},
       100000,
       1000,
       {"ratio"},
       BuildGraded},
      {{"cycle",
        "three disjoint thin tetrahedra in a pinwheel whose behind relation is cyclic seen "
        "from the eye at (0,0,10) (tet 0 over 1 over 2 over 0); cells=N makes about N/3 "
        "copies, copy (i,j) at (7i,7j,0) seen from (7i,7j,10). Keys: cells (default 3 = one "
        "copy), seed (unused)."},
       3,
       1,
       {},
       BuildCycle},
      {{"slivers",
        "ill-shaped cells: a lattice of free, randomly turned slivers (two crossing edges "
        "2*flat apart) and needles (a triangle of radius flat, a vertex 2 away), beside a "
        "conforming slab of flat cells and a bundle of needle cells: nonconvex, "
        "disconnected. Keys: cells (default 2000), seed, flat (default 1e-3, 1e-6..0.5)."},
       2000,
       1000,
       {"flat"},
       BuildSlivers},
      {{"intersecting",
        "corrupt data: pairs of cells that pass through each other (a stick along x and the "
        "same stick turned 90 degrees about z, crossing at the origin, seen from (0,0,10)); "
        "cells=N makes about N/2 pairs, pair (i,j) at (7i,7j,0). Keys: cells (default 2), "
        "seed (unused)."},
       2,
       2,
       {},
       BuildIntersecting},
  };
  return registry;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

std::string CellsText(uint64_t n) {
  if (n >= 1000000 && n % 1000000 == 0) return std::to_string(n / 1000000) + "M";
  if (n >= 1000 && n % 1000 == 0) return std::to_string(n / 1000) + "k";
  return std::to_string(n);
}

// "250000", "250k", "1.5M": a whole number of tets, k = 1e3, M = 1e6.
bool ParseCells(std::string_view text, uint64_t* out) {
  double scale = 1;
  if (!text.empty() && (text.back() == 'k' || text.back() == 'K')) scale = 1e3;
  if (!text.empty() && text.back() == 'M') scale = 1e6;
  if (scale != 1) text.remove_suffix(1);
  if (text.empty() || text.size() > 20) return false;
  uint64_t whole = 0, frac = 0, frac_scale = 1;
  size_t dot = text.find('.');
  std::string_view w = text.substr(0, dot);
  if (w.empty()) return false;
  auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), whole);
  if (ec != std::errc() || p != w.data() + w.size()) return false;
  if (dot != std::string_view::npos) {
    std::string_view f = text.substr(dot + 1);
    if (f.empty() || f.size() > 6 || scale == 1) return false;
    for (char c : f) {
      if (c < '0' || c > '9') return false;
      frac = frac * 10 + static_cast<uint64_t>(c - '0');
      frac_scale *= 10;
    }
  }
  if (whole > (uint64_t{1} << 40)) return false;
  const uint64_t s = static_cast<uint64_t>(scale);
  if ((frac * s) % frac_scale != 0) return false;  // e.g. 1.0005k is not whole
  *out = whole * s + frac * s / frac_scale;
  return true;
}

RawMesh MakeSceneOrThrow(std::string_view spec) {
  SceneArgs args;
  args.source = "builtin:" + std::string(spec);
  std::vector<std::string_view> tokens;
  for (size_t start = 0;;) {
    size_t comma = spec.find(',', start);
    tokens.push_back(
        Trim(spec.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  const SceneEntry* entry = nullptr;
  for (const SceneEntry& e : Registry())
    if (e.info.name == tokens[0]) entry = &e;
  if (entry == nullptr) {
    std::string names;
    for (const SceneEntry& e : Registry()) names += (names.empty() ? "" : ", ") + e.info.name;
    args.Fail("unknown scene '" + std::string(tokens[0]) + "' (scenes: " + names + ")");
  }
  std::vector<std::string> keys = {"cells", "seed"};
  keys.insert(keys.end(), entry->keys.begin(), entry->keys.end());
  // Every scene's, applied after the build (scene_options.cpp).
  for (const char* k : {"degenerate", "duplicate", "scale", "offset"}) keys.push_back(k);

  args.cells = entry->default_cells;
  std::vector<std::string> seen;
  for (size_t t = 1; t < tokens.size(); ++t) {
    const std::string_view tok = tokens[t];
    const size_t eq = tok.find('=');
    if (eq == std::string_view::npos || eq == 0)
      args.Fail("expected key=value, got '" + std::string(tok) + "'");
    const std::string key(Trim(tok.substr(0, eq)));
    const std::string value(Trim(tok.substr(eq + 1)));
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      std::string list;
      for (const std::string& k : keys) list += (list.empty() ? "" : ", ") + k;
      args.Fail("unknown key '" + key + "' (keys: " + list + ")");
    }
    if (std::find(seen.begin(), seen.end(), key) != seen.end())
      args.Fail("key '" + key + "' given twice");
    seen.push_back(key);
    if (key == "cells") {
      if (!ParseCells(value, &args.cells))
        args.Fail("bad value '" + value +
                  "' for cells (expected a whole number of tets like 250000, 250k or 1.5M)");
      if (args.cells < entry->min_cells || args.cells > kMaxCells)
        args.Fail("cells=" + value + " is out of range (" + entry->info.name + " accepts " +
                  CellsText(entry->min_cells) + ".." + CellsText(kMaxCells) + ")");
    } else if (key == "seed") {
      auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), args.seed);
      if (value.empty() || ec != std::errc() || p != value.data() + value.size())
        args.Fail("bad value '" + value + "' for seed (expected an integer 0.." +
                  std::to_string(std::numeric_limits<uint64_t>::max()) + ")");
    } else if (key == "degenerate" || key == "scale" || key == "offset") {
      args.extra.emplace_back(key, value);
    } else if (key == "duplicate") {
      if (value != "unused" && value != "crack")
        args.Fail("bad value '" + value + "' for duplicate (expected unused or crack)");
      args.duplicate = value;
    } else {
      args.extra.emplace_back(key, value);
    }
  }
  // Read here so the builders never see them among their own keys.
  args.degenerate = static_cast<uint64_t>(args.Int("degenerate", 0, 0, 1000000));
  args.scale = args.Real("scale", 1, 1e-12, 1e12);
  args.offset = args.Real("offset", 0, -1e12, 1e12);
  std::erase_if(args.extra, [](const auto& kv) {
    return kv.first == "degenerate" || kv.first == "scale" || kv.first == "offset";
  });
  RawMesh mesh = entry->build(args);
  ApplySceneOptions(args, &mesh);
  mesh.source = args.source;
  return mesh;
}

}  // namespace

int64_t SceneArgs::Int(std::string_view key, int64_t def, int64_t lo, int64_t hi) const {
  for (const auto& [k, value] : extra) {
    if (k != key) continue;
    int64_t v = 0;
    auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (value.empty() || ec != std::errc() || p != value.data() + value.size() || v < lo || v > hi)
      Fail("bad value '" + value + "' for " + k + " (expected an integer " + std::to_string(lo) +
           ".." + std::to_string(hi) + ")");
    return v;
  }
  return def;
}

double SceneArgs::Real(std::string_view key, double def, double lo, double hi) const {
  for (const auto& [k, value] : extra) {
    if (k != key) continue;
    double v = 0;
    auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (value.empty() || ec != std::errc() || p != value.data() + value.size() ||
        !(v >= lo && v <= hi)) {
      char range[64];
      std::snprintf(range, sizeof range, "%g..%g", lo, hi);
      Fail("bad value '" + value + "' for " + k + " (expected a number " + range + ")");
    }
    return v;
  }
  return def;
}

bool SceneArgs::Has(std::string_view key) const {
  for (const auto& kv : extra)
    if (kv.first == key) return true;
  return false;
}

void ChooseBoxGrid(double tets, int* n, int* m) {
  const double cubes = tets / 6;
  const int n0 = std::max(1, static_cast<int>(std::cbrt(cubes)));
  double best = -1;
  for (int cn = std::max(1, n0 - 1); cn <= n0 + 2; ++cn) {
    const int cm = std::max(1, static_cast<int>(std::lround(cubes / (double(cn) * cn))));
    if (cm < cn - 1) continue;  // keep it near cubic: n = n0 - 1 always qualifies
    const double err = std::abs(double(cn) * cn * cm - cubes);
    if (best < 0 || err < best) best = err, *n = cn, *m = cm;
  }
}

double BlobField(double x, double y, double z) {
  // centre x, y, z; width; weight.
  static constexpr double kBlob[4][5] = {{0.30, 0.30, 0.35, 0.18, 1.0},
                                         {0.72, 0.40, 0.62, 0.14, 0.8},
                                         {0.45, 0.75, 0.30, 0.20, 0.6},
                                         {0.62, 0.65, 0.82, 0.10, 0.9}};
  double s = 0;
  for (const auto& b : kBlob) {
    const double dx = x - b[0], dy = y - b[1], dz = z - b[2];
    s += b[4] * std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * b[3] * b[3]));
  }
  constexpr double kPi = 3.14159265358979323846;
  return s + 0.25 * std::sin(3 * kPi * x) * std::sin(2 * kPi * y) * std::sin(2.5 * kPi * z);
}

void AddBlobField(RawMesh* mesh) {
  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  double hi[3] = {-lo[0], -lo[1], -lo[2]};
  const std::vector<double>& p = mesh->positions;
  for (size_t i = 0; i < p.size(); i += 3)
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], p[i + a]), hi[a] = std::max(hi[a], p[i + a]);
  double inv[3];
  for (int a = 0; a < 3; ++a) inv[a] = hi[a] > lo[a] ? 1 / (hi[a] - lo[a]) : 0;
  AddField(mesh, "scalar", [&](double x, double y, double z) {
    return BlobField((x - lo[0]) * inv[0], (y - lo[1]) * inv[1], (z - lo[2]) * inv[2]);
  });
}

}  // namespace scene_internal

const std::vector<SceneInfo>& ListScenes() {
  static const std::vector<SceneInfo> scenes = [] {
    std::vector<SceneInfo> s;
    for (const auto& e : scene_internal::Registry()) s.push_back(e.info);
    return s;
  }();
  return scenes;
}

Result<RawMesh> MakeScene(std::string_view spec) {
  try {
    return scene_internal::MakeSceneOrThrow(spec);
  } catch (const scene_internal::SceneError& e) {
    return Status::Error(e.what());
  } catch (const std::bad_alloc&) {
    return Status::Error("builtin:" + std::string(spec) +
                         ": out of memory building the scene (lower cells)");
  }
}

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
// Shared helpers of the renderer tests: a mesh with its scalar, transfer function and
// sorter, loaded once per test process; cameras outside and inside a mesh; orders; image
// differences.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/audit/point_location.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/visibility_sorter.h"
#include "render/image.h"
#include "render/render_settings.h"
#include "render/scalar_source.h"
#include "render/transfer_function.h"
#include "test_paths.h"

namespace xmpvo::test {

struct RenderScene {
  std::string spec;
  TetMesh mesh;
  Topology topo;
  ScalarSource scalar;
  std::unique_ptr<TransferFunction> tf;
  Vec3 lo, hi, centre;
  double diagonal = 0;

  RenderSettings Settings(const Camera& cam) const {
    RenderSettings s;
    s.camera = cam;
    s.scalar = &scalar;
    s.transfer = tf.get();
    s.background = {0.05f, 0.05f, 0.1f, 1.0f};
    return s;
  }
  std::vector<uint32_t> Order(const Camera& cam, SortMethod method = SortMethod::kXmpvo) const {
    SortParams params;
    params.method = method;
    View view;
    view.eye = cam.eye;
    view.camera = cam;
    return MakeSorter(mesh, topo, params)->Sort(view).order;
  }
};

// The transfer function of these tests: opaque enough that cells hide each other, with a
// strong colour ramp so that a wrong order shows.
inline TransferFunctionSpec TestTransferFunction() {
  TransferFunctionSpec spec;
  spec.points = {{0.0, {0.0f, 0.1f, 1.0f, 0.05f}},
                 {0.3, {0.0f, 1.0f, 0.3f, 0.4f}},
                 {0.6, {1.0f, 1.0f, 0.0f, 0.1f}},
                 {1.0, {1.0f, 0.0f, 0.0f, 0.6f}}};
  return spec;  // unit_length: the default, diagonal / 50
}

inline const RenderScene& GetRenderScene(const std::string& spec) {
  static std::map<std::string, std::unique_ptr<RenderScene>> cache;
  auto it = cache.find(spec);
  if (it != cache.end()) return *it->second;
  auto s = std::make_unique<RenderScene>();
  s->spec = spec;
  Result<TetMesh> mesh = LoadMesh(spec);
  EXPECT_TRUE(mesh.ok()) << mesh.message();
  s->mesh = std::move(mesh).value();
  s->topo = BuildTopology(s->mesh).value();
  s->scalar = ResolveScalar(s->mesh, "").value();
  s->diagonal = BoundingDiagonal(s->mesh);
  s->tf = std::make_unique<TransferFunction>(
      TransferFunction::Create(TestTransferFunction(), s->scalar.lo, s->scalar.hi, s->diagonal)
          .value());
  for (int k = 0; k < 3; ++k) s->lo[k] = s->hi[k] = s->mesh.position(0)[k];
  for (uint32_t v = 0; v < s->mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) {
      s->lo[k] = std::min(s->lo[k], s->mesh.position(v)[k]);
      s->hi[k] = std::max(s->hi[k], s->mesh.position(v)[k]);
    }
  for (int k = 0; k < 3; ++k) s->centre[k] = (s->lo[k] + s->hi[k]) / 2;
  return *cache.emplace(spec, std::move(s)).first->second;
}

inline Camera MakeCamera(const Vec3& eye, const Vec3& target, uint32_t w, uint32_t h,
                         double fov = 40) {
  Camera c;
  c.eye = eye;
  c.target = target;
  c.up = {0, 0, 1};
  c.fov_deg = fov;
  c.width = w;
  c.height = h;
  return c;
}

// A view from outside the mesh, the whole mesh in the picture.
inline Camera OutsideCamera(const RenderScene& s, uint32_t w = 160, uint32_t h = 120) {
  const double d = s.diagonal;
  return MakeCamera(Add(s.centre, {0.75 * d, -0.55 * d, 0.45 * d}), s.centre, w, h, 45);
}

// A view from `eye` inside the hull, looking across the mesh with a wide field.
inline Camera InsideCamera(const RenderScene& s, const Vec3& eye, uint32_t w = 160,
                           uint32_t h = 120) {
  const double d = s.diagonal;
  return MakeCamera(eye, Add(s.centre, {0.4 * d, 0.15 * d, -0.1 * d}), w, h, 70);
}

// A point near the centre inside a cell (want_cell) or in no cell (a cavity, a hole, a gap
// between parts) but inside the bounding box; searched on a deterministic lattice.
inline bool FindEye(const RenderScene& s, bool want_cell, Vec3* eye) {
  for (int r = 0; r < 12; ++r)
    for (int i = 0; i < 27; ++i) {
      const double f = 0.03 + 0.035 * r;
      const Vec3 p = {s.centre[0] + f * (s.hi[0] - s.lo[0]) * (i % 3 - 1) + 1e-3 * r,
                      s.centre[1] + f * (s.hi[1] - s.lo[1]) * (i / 3 % 3 - 1) + 2e-3 * r,
                      s.centre[2] + f * (s.hi[2] - s.lo[2]) * (i / 9 - 1) + 3e-3 * r};
      if (LocatePoint(s.mesh, p).empty() != want_cell) {
        *eye = p;
        return true;
      }
    }
  return false;
}

struct ImageDiff {
  double max_abs = 0;
  uint64_t above = 0;  // channel values differing by more than the threshold
};
inline ImageDiff Diff(const Image& a, const Image& b, double threshold) {
  ImageDiff d;
  EXPECT_EQ(a.rgba.size(), b.rgba.size());
  for (size_t i = 0; i < std::min(a.rgba.size(), b.rgba.size()); ++i) {
    const double e = std::abs(double(a.rgba[i]) - b.rgba[i]);
    d.max_abs = std::max(d.max_abs, e);
    d.above += e > threshold;
  }
  return d;
}

inline bool BitIdentical(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.rgba.size() == b.rgba.size() &&
         std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
}

}  // namespace xmpvo::test

#include "engine/sort/face_sides.h"

#include <cfloat>
#include <cmath>

#include "engine/geometry/predicates.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

// Shewchuk's static bound for a 3x3 determinant of rounded coordinate differences,
// evaluated as below: |computed - exact| <= kBound * permanent.
constexpr double kEps = DBL_EPSILON / 2;
constexpr double kBound = (7.0 + 56.0 * kEps) * kEps;

}  // namespace

uint32_t CellsInFrustum(const TetMesh& mesh, const Camera& camera, std::vector<uint8_t>& visible) {
  const uint32_t nv = mesh.num_vertices(), nt = mesh.num_tets();
  visible.assign(nt, 1);
  CameraFrame f;
  if (!MakeCameraFrame(camera, f)) return 0;
  const Vec3 side[4] = {
      Sub(Scale(f.forward, f.tan_half_x), f.right), Add(Scale(f.forward, f.tan_half_x), f.right),
      Sub(Scale(f.forward, f.tan_half_y), f.up), Add(Scale(f.forward, f.tan_half_y), f.up)};
  // Bit j per vertex: clearly outside side plane j (margin far above the rounding).
  std::vector<uint8_t> out(nv);
  ParallelFor<uint32_t>(0, nv, 4096, [&](uint32_t v) {
    const Vec3 q = Sub({mesh.position(v)[0], mesh.position(v)[1], mesh.position(v)[2]}, camera.eye);
    const double margin = 1e-9 * (std::abs(q[0]) + std::abs(q[1]) + std::abs(q[2]));
    uint8_t bits = 0;
    for (int j = 0; j < 4; ++j)
      if (Dot(side[j], q) < -margin * (1.0 + Length(side[j]))) bits = uint8_t(bits | (1u << j));
    out[v] = bits;
  });
  return ParallelSum<uint32_t, uint32_t>(0, nt, 4096, [&](uint32_t lo, uint32_t hi) {
    uint32_t hidden = 0;
    for (uint32_t t = lo; t < hi; ++t) {
      const uint32_t* c = mesh.tet(t);
      if (out[c[0]] & out[c[1]] & out[c[2]] & out[c[3]]) {
        visible[t] = 0;
        ++hidden;
      }
    }
    return hidden;
  });
}

uint64_t ClassifyFaces(const TetMesh& mesh, const Topology& topo, const Vec3& eye,
                       std::vector<uint8_t>& masks, uint64_t& exact_fallbacks,
                       const std::vector<uint8_t>* visible) {
  const uint32_t nt = mesh.num_tets();
  struct Counts {
    uint64_t arcs = 0, exact = 0;
    Counts operator+(const Counts& o) const { return {arcs + o.arcs, exact + o.exact}; }
  };
  // Each tet evaluates its own four faces (so every interior face twice, once from each
  // side) in one pass, without branches on the outcome; the two sides agree because each
  // sign is exact. Evaluating each face once, by the tet with the smaller index, and
  // mirroring the answer in a second pass did half the arithmetic but branched on the
  // neighbour's index and the sign, which a mesh in Hilbert order makes unpredictable.
  // 1 thread: a 990k-cell Gmsh mesh (t5_voids.geo, -clscale 0.218) 70 -> 19 ms,
  // manyholes_h0.2.msh 19 -> 3.3 ms; the generated scenes, whose slab order kept those
  // branches predictable, lost: builtin:cheese 1M 12 -> 15 ms.
  masks.resize(nt);
  const Counts total = ParallelSum<Counts, uint32_t>(0, nt, 2048, [&](uint32_t lo, uint32_t hi) {
    Counts c;
    for (uint32_t t = lo; t < hi; ++t) {
      const uint32_t* v = mesh.tet(t);
      const uint32_t* nb = &topo.tet_neighbor[4 * size_t(t)];
      if (visible && !(*visible)[t]) {
        masks[t] = 0;
        continue;
      }
      double q[4][3];  // vertices relative to the eye, rounded as the filter's bound assumes
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) q[i][k] = mesh.position(v[i])[k] - eye[k];
      // The four face determinants det[a, b, c] (a, b, c = kTetFace[k]) share their cross
      // products: det0 = q1.(q2 x q3), det1 = -q0.(q2 x q3), det2 = q0.(q1 x q3),
      // det3 = -q0.(q1 x q2). Each is one value times a 2x2 minor, summed over three terms,
      // as in Shewchuk's orient3d (transposed), so his static bound holds with the
      // matching permanent.
      auto cross = [](const double* x, const double* y, double out[3], double p[3]) {
        const double xy_z = x[1] * y[2], xz_y = x[2] * y[1], xz_x = x[2] * y[0], xx_z = x[0] * y[2],
                     xx_y = x[0] * y[1], xy_x = x[1] * y[0];
        out[0] = xy_z - xz_y;
        out[1] = xz_x - xx_z;
        out[2] = xx_y - xy_x;
        p[0] = std::abs(xy_z) + std::abs(xz_y);
        p[1] = std::abs(xz_x) + std::abs(xx_z);
        p[2] = std::abs(xx_y) + std::abs(xy_x);
      };
      double c23[3], p23[3], c13[3], p13[3], c12[3], p12[3];
      cross(q[2], q[3], c23, p23);
      cross(q[1], q[3], c13, p13);
      cross(q[1], q[2], c12, p12);
      auto dot = [](const double* x, const double* y) {
        return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
      };
      auto absdot = [](const double* x, const double* p) {
        return std::abs(x[0]) * p[0] + std::abs(x[1]) * p[1] + std::abs(x[2]) * p[2];
      };
      const double det[4] = {dot(q[1], c23), -dot(q[0], c23), dot(q[0], c13), -dot(q[0], c12)};
      const double perm[4] = {absdot(q[1], p23), absdot(q[0], p23), absdot(q[0], p13),
                              absdot(q[0], p12)};
      uint32_t mask = 0;
      for (int k = 0; k < 4; ++k) {
        const uint32_t n = nb[k];
        if (n == kNoCell || (visible && !(*visible)[n])) continue;
        const double bound = kBound * perm[k];
        // Orient3d(face, eye) = -det: > 0 when the eye is on the face's outer side.
        int side = int(-det[k] > bound) - int(det[k] > bound);
        if (!(std::abs(det[k]) > bound)) {
          ++c.exact;
          side = Orient3d(mesh.position(v[kTetFace[k][0]]), mesh.position(v[kTetFace[k][1]]),
                          mesh.position(v[kTetFace[k][2]]), eye.data());
        }
        // Neighbour on the eye's side: in front (bit 4 + k); on the other: behind (bit k).
        mask |= (uint32_t(side > 0) << (4 + k)) | (uint32_t(side < 0) << k);
        c.arcs += uint64_t(side != 0) & uint64_t(n > t);  // each face counted once
      }
      masks[t] = uint8_t(mask);
    }
    return c;
  });
  exact_fallbacks += total.exact;
  return total.arcs;
}

}  // namespace xmpvo

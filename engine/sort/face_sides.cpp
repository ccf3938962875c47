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
  // Pass 1: each interior face is evaluated once, by the tet with the smaller index,
  // which records the answer for its own side.
  std::vector<uint8_t> own(nt);
  const Counts total = ParallelSum<Counts, uint32_t>(0, nt, 2048, [&](uint32_t lo, uint32_t hi) {
    Counts c;
    for (uint32_t t = lo; t < hi; ++t) {
      const uint32_t* v = mesh.tet(t);
      const uint32_t* nb = &topo.tet_neighbor[4 * size_t(t)];
      uint8_t mask = 0;
      if (visible && !(*visible)[t]) {
        own[t] = 0;
        continue;
      }
      for (int k = 0; k < 4; ++k) {
        if (nb[k] == kNoCell || nb[k] < t || (visible && !(*visible)[nb[k]])) continue;
        const double* pa = mesh.position(v[kTetFace[k][0]]);
        const double* pb = mesh.position(v[kTetFace[k][1]]);
        const double* pc = mesh.position(v[kTetFace[k][2]]);
        // det[a-e, b-e, c-e] = -Orient3d(a, b, c, eye), with Shewchuk's static filter.
        const double ax = pa[0] - eye[0], ay = pa[1] - eye[1], az = pa[2] - eye[2];
        const double bx = pb[0] - eye[0], by = pb[1] - eye[1], bz = pb[2] - eye[2];
        const double cx = pc[0] - eye[0], cy = pc[1] - eye[1], cz = pc[2] - eye[2];
        const double bycz = by * cz, bzcy = bz * cy, czay = cz * ay, cyaz = cy * az, aybz = ay * bz,
                     azby = az * by;
        const double det = ax * (bycz - bzcy) + bx * (cyaz - czay) + cx * (aybz - azby);
        const double perm = std::abs(ax) * (std::abs(bycz) + std::abs(bzcy)) +
                            std::abs(bx) * (std::abs(cyaz) + std::abs(czay)) +
                            std::abs(cx) * (std::abs(aybz) + std::abs(azby));
        int side;  // Orient3d(face, eye): > 0 when the eye is on the face's outer side
        if (det > kBound * perm)
          side = -1;
        else if (-det > kBound * perm)
          side = 1;
        else {
          ++c.exact;
          side = Orient3d(pa, pb, pc, eye.data());
        }
        if (side > 0)
          mask |= uint8_t(1u << (4 + k));  // neighbour is on the eye's side: in front
        else if (side < 0)
          mask |= uint8_t(1u << k);  // neighbour behind
        c.arcs += side != 0;
      }
      own[t] = mask;
    }
    return c;
  });
  // Pass 2: the other side of each face takes the answer, mirrored.
  masks.resize(nt);
  ParallelFor<uint32_t>(0, nt, 4096, [&](uint32_t t) {
    const uint32_t* nb = &topo.tet_neighbor[4 * size_t(t)];
    const uint8_t partner = topo.neighbor_face[t];
    uint8_t mask = own[t];
    for (int k = 0; k < 4; ++k) {
      if (nb[k] == kNoCell || nb[k] > t) continue;  // own[] is 0 toward invisible cells
      const int j = (partner >> (2 * k)) & 3;
      const uint8_t other = own[nb[k]];
      if (other & (1u << (4 + j)))
        mask |= uint8_t(1u << k);  // t is in front of it: it is behind t
      else if (other & (1u << j))
        mask |= uint8_t(1u << (4 + k));
    }
    masks[t] = mask;
  });
  exact_fallbacks += total.exact;
  return total.arcs;
}

}  // namespace xmpvo

#include "engine/sort/face_sides.h"

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>

#include "engine/geometry/predicates.h"
#include "engine/util/check.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

// Shewchuk's static bound for a 3x3 determinant of rounded coordinate differences,
// evaluated as below: |computed - exact| <= kBound * permanent.
constexpr double kEps = DBL_EPSILON / 2;
constexpr double kBound = (7.0 + 56.0 * kEps) * kEps;

// Bits set in a nibble (std::popcount is a library call without -mpopcnt).
constexpr uint8_t kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

// A batch of tets, lane l of every array: q holds their vertices relative to the eye.
constexpr int kBatch = 16;
struct FaceBatch {
  alignas(64) double q[4][3][kBatch];
  // Per tet: bit k when the eye is clearly on the inner side of face k's plane (det >
  // bound: the neighbour across it is behind), bit 4 + k when clearly on the outer side
  // (the neighbour is in front), bit 8 + k when the filter cannot tell.
  alignas(64) int64_t bits[kBatch];
};

// The four face determinants of each tet of the batch, written so that the compiler
// vectorizes across tets (AVX2 chosen at run time where the CPU has it), and their signs
// where Shewchuk's static bound decides them. Neither clone has FMA, so every lane rounds
// exactly the operations of his orient3d filter (transposed) and the bound holds with the
// matching permanent: det0 = q1.(q2 x q3), det1 = -q0.(q2 x q3), det2 = q0.(q1 x q3),
// det3 = -q0.(q1 x q2) (the cross products are shared).
__attribute__((target_clones("avx2", "default"))) void FaceDeterminants(FaceBatch& b) {
  for (int l = 0; l < kBatch; ++l) {
    const double x0 = b.q[0][0][l], y0 = b.q[0][1][l], z0 = b.q[0][2][l];
    const double x1 = b.q[1][0][l], y1 = b.q[1][1][l], z1 = b.q[1][2][l];
    const double x2 = b.q[2][0][l], y2 = b.q[2][1][l], z2 = b.q[2][2][l];
    const double x3 = b.q[3][0][l], y3 = b.q[3][1][l], z3 = b.q[3][2][l];
    // Cross products x X y: (x1 y2 - x2 y1, x2 y0 - x0 y2, x0 y1 - x1 y0) and their
    // permanents (sums of the magnitudes of the products).
    const double a23 = y2 * z3, b23 = z2 * y3, c23 = z2 * x3, d23 = x2 * z3, e23 = x2 * y3,
                 f23 = y2 * x3;
    const double a13 = y1 * z3, b13 = z1 * y3, c13 = z1 * x3, d13 = x1 * z3, e13 = x1 * y3,
                 f13 = y1 * x3;
    const double a12 = y1 * z2, b12 = z1 * y2, c12 = z1 * x2, d12 = x1 * z2, e12 = x1 * y2,
                 f12 = y1 * x2;
    const double cx23 = a23 - b23, cy23 = c23 - d23, cz23 = e23 - f23;
    const double cx13 = a13 - b13, cy13 = c13 - d13, cz13 = e13 - f13;
    const double cx12 = a12 - b12, cy12 = c12 - d12, cz12 = e12 - f12;
    const double px23 = std::abs(a23) + std::abs(b23), py23 = std::abs(c23) + std::abs(d23),
                 pz23 = std::abs(e23) + std::abs(f23);
    const double px13 = std::abs(a13) + std::abs(b13), py13 = std::abs(c13) + std::abs(d13),
                 pz13 = std::abs(e13) + std::abs(f13);
    const double px12 = std::abs(a12) + std::abs(b12), py12 = std::abs(c12) + std::abs(d12),
                 pz12 = std::abs(e12) + std::abs(f12);
    const double det[4] = {x1 * cx23 + y1 * cy23 + z1 * cz23, -(x0 * cx23 + y0 * cy23 + z0 * cz23),
                           x0 * cx13 + y0 * cy13 + z0 * cz13, -(x0 * cx12 + y0 * cy12 + z0 * cz12)};
    const double ax0 = std::abs(x0), ay0 = std::abs(y0), az0 = std::abs(z0);
    const double perm[4] = {std::abs(x1) * px23 + std::abs(y1) * py23 + std::abs(z1) * pz23,
                            ax0 * px23 + ay0 * py23 + az0 * pz23,
                            ax0 * px13 + ay0 * py13 + az0 * pz13,
                            ax0 * px12 + ay0 * py12 + az0 * pz12};
    int64_t bits = 0;
    for (int k = 0; k < 4; ++k) {
      const double bound = kBound * perm[k];
      bits |= (int64_t(det[k] > bound) << k) | (int64_t(-det[k] > bound) << (4 + k)) |
              (int64_t(!(std::abs(det[k]) > bound)) << (8 + k));
    }
    b.bits[l] = bits;
  }
}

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
  // side) without branches on the outcome; the two sides agree because each sign is
  // exact. Evaluating each face once and mirroring the answer branched on the neighbour's
  // index and the sign, which a mesh in Hilbert order makes unpredictable (a 990k-cell
  // Gmsh mesh: 70 ms; per tet, branch-free: 19 ms). Batches of kBatch tets then split the
  // work into a gather of eye-relative vertices, the determinants vectorized across tets,
  // and a mask assembly that reads has_neighbor instead of the 16 MB neighbour array.
  // 1 thread: builtin:cheese 1M 16 -> 8 ms, the Gmsh mesh 19 -> 10-12 ms; same masks.
  XMPVO_CHECK_EQ(topo.has_neighbor.size(), size_t(nt));  // a Topology from BuildTopology
  masks.resize(nt);
  const Counts total = ParallelSum<Counts, uint32_t>(0, nt, 2048, [&](uint32_t lo, uint32_t hi) {
    Counts c;
    FaceBatch b;
    for (uint32_t t0 = lo; t0 < hi; t0 += kBatch) {
      const uint32_t m = std::min<uint32_t>(kBatch, hi - t0);
      for (uint32_t l = 0; l < m; ++l) {
        const uint32_t* v = mesh.tet(t0 + l);
        for (int i = 0; i < 4; ++i) {
          const double* p = mesh.position(v[i]);
          for (int k = 0; k < 3; ++k) b.q[i][k][l] = p[k] - eye[k];
        }
      }
      for (uint32_t l = m; l < kBatch; ++l)
        for (int i = 0; i < 4; ++i)
          for (int k = 0; k < 3; ++k) b.q[i][k][l] = 0;
      FaceDeterminants(b);
      for (uint32_t l = 0; l < m; ++l) {
        const uint32_t t = t0 + l;
        if (visible && !(*visible)[t]) {
          masks[t] = 0;
          continue;
        }
        uint32_t present = topo.has_neighbor[t];  // faces with a (visible) neighbour
        if (visible) {
          const uint32_t* nb = &topo.tet_neighbor[4 * size_t(t)];
          for (int k = 0; k < 4; ++k)
            if (nb[k] != kNoCell && !(*visible)[nb[k]]) present &= ~(1u << k);
        }
        const uint32_t bits = uint32_t(b.bits[l]);
        uint32_t mask = bits & (present | present << 4);
        for (uint32_t unsure = (bits >> 8) & present; unsure; unsure &= unsure - 1) {
          const int k = std::countr_zero(unsure);
          ++c.exact;
          const uint32_t* v = mesh.tet(t);
          // Orient3d(face, eye) > 0 when the eye is on the face's outer side.
          const int side =
              Orient3d(mesh.position(v[kTetFace[k][0]]), mesh.position(v[kTetFace[k][1]]),
                       mesh.position(v[kTetFace[k][2]]), eye.data());
          mask |= (uint32_t(side > 0) << (4 + k)) | (uint32_t(side < 0) << k);
        }
        // Neighbour on the eye's side: in front (bit 4 + k); on the other: behind (bit k).
        masks[t] = uint8_t(mask);
        c.arcs += kBits[mask & 15] + kBits[mask >> 4];  // every arc seen from both of its cells
      }
    }
    return c;
  });
  exact_fallbacks += total.exact;
  return total.arcs / 2;
}

}  // namespace xmpvo

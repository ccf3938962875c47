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

uint64_t ClassifyFaces(const TetMesh& mesh, const Topology& topo, const Vec3& eye,
                       std::vector<uint8_t>& masks, uint64_t& exact_fallbacks) {
  const uint32_t nt = mesh.num_tets();
  masks.resize(nt);
  struct Counts {
    uint64_t arcs = 0, exact = 0;
    Counts operator+(const Counts& o) const { return {arcs + o.arcs, exact + o.exact}; }
  };
  const Counts total = ParallelSum<Counts, uint32_t>(0, nt, 2048, [&](uint32_t lo, uint32_t hi) {
    Counts c;
    for (uint32_t t = lo; t < hi; ++t) {
      const uint32_t* v = mesh.tet(t);
      // Differences q_i = p_i - eye, shared by the four faces, then the six 2x2 minors
      // in (y, z) and their permanents, each shared by two faces.
      double q[4][3];
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) q[i][k] = mesh.position(v[i])[k] - eye[k];
      double m[4][4], pm[4][4];
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
          const double a = q[i][1] * q[j][2], b = q[i][2] * q[j][1];
          m[i][j] = a - b;
          m[j][i] = -m[i][j];
          pm[i][j] = pm[j][i] = std::abs(a) + std::abs(b);
        }
      uint8_t mask = 0;
      for (int k = 0; k < 4; ++k) {
        if (topo.tet_neighbor[4 * size_t(t) + k] == kNoCell) continue;
        const int a = kTetFace[k][0], b = kTetFace[k][1], cc = kTetFace[k][2];
        // det[q_a, q_b, q_c] = -Orient3d(p_a, p_b, p_c, eye).
        const double det = q[a][0] * m[b][cc] + q[b][0] * m[cc][a] + q[cc][0] * m[a][b];
        const double perm =
            std::abs(q[a][0]) * pm[b][cc] + std::abs(q[b][0]) * pm[cc][a] + std::abs(q[cc][0]) * pm[a][b];
        int side;  // Orient3d(face, eye): > 0 when the eye is on the face's outer side
        if (det > kBound * perm) side = -1;
        else if (-det > kBound * perm) side = 1;
        else {
          ++c.exact;
          side = Orient3d(mesh.position(v[a]), mesh.position(v[b]), mesh.position(v[cc]), eye.data());
        }
        if (side > 0) mask |= uint8_t(1u << (4 + k));  // neighbour is on the eye's side: in front
        else if (side < 0) mask |= uint8_t(1u << k);   // neighbour behind
        c.arcs += side != 0;
      }
      masks[t] = mask;
    }
    return c;
  });
  exact_fallbacks += total.exact;
  return total.arcs / 2;  // each interior face was seen from both sides
}

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
#include "render/reference_renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <new>

#include "engine/audit/face_scene.h"
#include "engine/audit/point_location.h"
#include "engine/geometry/predicates.h"
#include "engine/mesh/topology.h"
#include "engine/util/parallel.h"
#include "engine/util/timer.h"
#include "render/scalar_source.h"

namespace xmpvo {

namespace {

struct Segment {
  double t_in, t_out;
  uint32_t tet;
  double s_front, s_back;
  double length;
  int k_in, k_out;  // entry and exit faces (-1: none)
};

// The segment of the ray eye + t d, t >= 0, through tet `t`, in world coordinates from
// barycentric coordinates (not the splat's camera-space planes): lambda_k(t) is affine in
// t, the segment is where all four are >= 0, and the scalar is sum lambda_k s_k. Where the
// float sign of lambda_k at the eye or of its slope may be wrong the exact predicates
// decide, and a ray lying in a face's plane is inside the cell on the side the symbolic
// displacement (eps, eps^2, eps^3) of PlanePerturbedSide points to: one cell of the two.
// `walk`: the faces to walk across to the next cells (bit k): those the ray enters or
// leaves by (all of them where it does so through an edge or a vertex, also when it only
// touches the cell there), and a face whose plane holds the ray and whose tie went to the
// other side (the cell beyond owns the stretch).
// `scalar` has one value per vertex, or with `per_tet` one per tet (constant in it).
bool ClipWorld(const TetMesh& mesh, const float* scalar, bool per_tet, const Vec3& eye,
               const Vec3& d, uint32_t t, Segment* sg, uint32_t* walk) {
  const uint32_t* v = mesh.tet(t);
  const double* p[4];
  for (int k = 0; k < 4; ++k) p[k] = mesh.position(v[k]);
  double c0[4], c1[4], w[4];  // lambda_k(t) = (c0 + t c1) / w
  for (int k = 0; k < 4; ++k) {
    const double* a = p[kTetFace[k][0]];
    const double* b = p[kTetFace[k][1]];
    const double* c = p[kTetFace[k][2]];
    const Vec3 ab = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const Vec3 ac = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec3 n = Cross(ab, ac);
    const Vec3 ea = {eye[0] - a[0], eye[1] - a[1], eye[2] - a[2]};
    const Vec3 pa = {p[k][0] - a[0], p[k][1] - a[1], p[k][2] - a[2]};
    // Oriented toward vertex k, so that lambda_k >= 0 inside.
    const double orient = Dot(n, pa) < 0 ? -1.0 : 1.0;
    const double vol = orient * Dot(n, pa);
    double f0 = orient * Dot(n, ea), f1 = orient * Dot(n, d);
    const double scale = std::abs(n[0]) + std::abs(n[1]) + std::abs(n[2]);
    const double tol0 = 1e-12 * scale * (std::abs(ea[0]) + std::abs(ea[1]) + std::abs(ea[2]));
    const double tol1 = 1e-12 * scale * (std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]));
    if (std::abs(f0) <= tol0 || std::abs(f1) <= tol1) {
      const int inner = Orient3d(a, b, c, p[k]);  // the side of the tet
      if (inner == 0) return false;               // flat: no volume, no segment
      // Signs made exact, magnitudes kept (they interpolate the scalar; where the true
      // value is 0 the tiny stand-in adds nothing to it).
      constexpr double kTiny = std::numeric_limits<double>::denorm_min();
      const int side0 = Orient3d(a, b, c, eye.data()) * inner;
      f0 = side0 * std::max(std::abs(f0), kTiny);
      if (side0 == 0) {
        int side1 = OrientDirection(a, b, c, d.data()) * inner;
        if (side1 == 0) {  // in the plane
          side1 = PlanePerturbedSide(a, b, c) * inner;
          if (side1 < 0) *walk |= 1u << k;
        }
        f1 = side1 * std::max(std::abs(f1), kTiny);
      }
    }
    c0[k] = f0, c1[k] = f1, w[k] = vol;
  }
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  int k_in = -1, k_out = -1;
  for (int k = 0; k < 4; ++k) {
    if (c1[k] == 0) {
      if (c0[k] < 0) return false;
      continue;
    }
    const double r = -c0[k] / c1[k];
    if (c1[k] > 0 && r > lo) lo = r, k_in = k;
    if (c1[k] < 0 && r < hi) hi = r, k_out = k;
  }
  // Faces within rounding of the entry or exit: the ray passes there through their edge.
  const double tol_t = 1e-9 * (lo + (std::isfinite(hi) ? std::abs(hi) : 0.0)) + 1e-300;
  if (hi >= lo - tol_t)
    for (int k = 0; k < 4; ++k)
      if (c1[k] != 0) {
        const double r = -c0[k] / c1[k];
        if (std::abs(r - lo) <= tol_t || std::abs(r - hi) <= tol_t) *walk |= 1u << k;
      }
  if (!(hi > lo)) return false;
  auto s_at = [&](double tt) {
    double num = 0, den = 0;
    for (int k = 0; k < 4; ++k) {
      const double lambda = std::max(0.0, (c0[k] + tt * c1[k]) / w[k]);
      num += lambda * scalar[v[k]];
      den += lambda;
    }
    return den > 0 ? num / den : scalar[v[0]];
  };
  sg->t_in = lo, sg->t_out = hi, sg->tet = t, sg->k_in = k_in, sg->k_out = k_out;
  sg->s_front = per_tet ? scalar[t] : s_at(lo);
  sg->s_back = per_tet ? scalar[t] : s_at(hi);
  sg->length = (hi - lo) * Length(d);
  return true;
}

// One segment's colour and opacity by its own quadrature (not TransferFunction::Integrate):
// the midpoint rule on n equal steps, each a slab of its midpoint's sigma and colour
// composited exactly, n doubled until two successive results differ by at most 3 * kTol
// per channel (the rule converges as 1 / n^2, so the last one is then within ~kTol).
constexpr double kSegmentTol = 1e-8;
constexpr int kMinSteps = 2, kMaxSteps = 1 << 14;

void SlabSum(const TransferFunction& tf, const Segment& s, int n, double out[4]) {
  const double h = s.length / n;
  double keep = 1;
  out[0] = out[1] = out[2] = 0;
  for (int i = 0; i < n; ++i) {
    const double u = (i + 0.5) / n;
    const TfSample x = tf.Evaluate(s.s_front + (s.s_back - s.s_front) * u);
    const double a = -std::expm1(-x.sigma * h);
    for (int c = 0; c < 3; ++c) out[c] += keep * x.rgb[c] * a;
    keep *= 1 - a;
  }
  out[3] = 1 - keep;
}

void IntegratePiece(const TransferFunction& tf, const Segment& s, double out[4]) {
  double prev[4];
  SlabSum(tf, s, kMinSteps, prev);
  for (int n = 2 * kMinSteps;; n *= 2) {
    SlabSum(tf, s, n, out);
    double diff = 0;
    for (int c = 0; c < 4; ++c) diff = std::max(diff, std::abs(out[c] - prev[c]));
    if (diff <= 3 * kSegmentTol || n >= kMaxSteps) return;
    std::copy(out, out + 4, prev);
  }
}

// The segment cut where its scalar crosses a control point (`knots`, increasing), each
// piece integrated on its own and composited front to back. Within a piece the integrand
// is smooth, so the doubling rule's error estimate holds; across a narrow opacity peak
// between two zero-opacity stretches every sample of the first rules can miss the peak
// and agree on 0 (0.007 off on the default job's frame 36 before this cut).
void IntegrateSegment(const TransferFunction& tf, const std::vector<double>& knots,
                      const Segment& s, double out[4]) {
  const double lo = std::min(s.s_front, s.s_back), hi = std::max(s.s_front, s.s_back);
  auto first = std::upper_bound(knots.begin(), knots.end(), lo);
  auto last = std::lower_bound(first, knots.end(), hi);
  if (first == last || !(hi > lo)) return IntegratePiece(tf, s, out);
  std::vector<double> cuts;  // in u, the fraction of the segment from its front
  cuts.reserve(size_t(last - first) + 2);
  cuts.push_back(0);
  for (auto it = first; it != last; ++it) cuts.push_back((*it - s.s_front) / (s.s_back - s.s_front));
  cuts.push_back(1);
  std::sort(cuts.begin(), cuts.end());
  out[0] = out[1] = out[2] = out[3] = 0;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    if (!(cuts[i + 1] > cuts[i])) continue;
    Segment piece = s;
    piece.s_front = s.s_front + (s.s_back - s.s_front) * cuts[i];
    piece.s_back = i + 2 == cuts.size() ? s.s_back : s.s_front + (s.s_back - s.s_front) * cuts[i + 1];
    piece.length = s.length * (cuts[i + 1] - cuts[i]);
    double part[4];
    IntegratePiece(tf, piece, part);
    const double keep = 1 - out[3];
    for (int c = 0; c < 4; ++c) out[c] += keep * part[c];
  }
}

}  // namespace

struct ReferenceRenderer::Impl : MeshFaceScenes {};

ReferenceRenderer::ReferenceRenderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ReferenceRenderer::ReferenceRenderer(ReferenceRenderer&&) noexcept = default;
ReferenceRenderer& ReferenceRenderer::operator=(ReferenceRenderer&&) noexcept = default;
ReferenceRenderer::~ReferenceRenderer() = default;

Result<ReferenceRenderer> ReferenceRenderer::Create(const TetMesh& mesh) {
  auto impl = std::make_unique<Impl>();
  try {
    if (Status st = impl->Build(mesh); !st.ok()) return st;
  } catch (const std::bad_alloc&) {
    return Status::Error(mesh.source + ": out of memory building the reference renderer's faces");
  }
  return ReferenceRenderer(std::move(impl));
}

Result<Image> ReferenceRenderer::Render(const RenderSettings& settings, RenderStats* stats) const {
  Timer timer;
  const Impl& im = *impl_;
  const TetMesh& mesh = *im.mesh;
  CameraFrame frame;
  if (Status st = CheckRenderSettings(mesh, settings, "reference render", &frame); !st.ok())
    return st;
  const Camera& cam = settings.camera;
  const Vec3 eye = cam.eye;
  try {
    // A scene for this eye: an idle one moved here, or a new one.
    Result<FaceScenePool::Lease> scene = im.scenes->Acquire(eye);
    if (!scene.ok()) return scene.status();

    // The cells containing the eye: their segments start at t = 0, and the face the ray
    // leaves them by may be one Embree's float test misses.
    std::vector<uint32_t> eye_cells;
    bool in_box = true;
    for (int k = 0; k < 3; ++k)
      in_box = in_box && eye[k] >= im.bbox.lo[k] && eye[k] <= im.bbox.hi[k];
    if (in_box)
      for (const LocatedCell& c : LocatePoint(mesh, eye)) eye_cells.push_back(c.tet);

    const float* scalar = settings.scalar->values.data();
    const bool per_tet = settings.scalar->per_tet;
    const TransferFunction& tf = *settings.transfer;
    const std::vector<double> knots = tf.ControlScalars();
    const std::array<float, 4> bg = settings.background;
    const float backoff = static_cast<float>(1e-6 * im.diagonal);
    const uint32_t width = cam.width, height = cam.height;
    const uint64_t tiles_x = (width + 3) / 4, packets = tiles_x * ((height + 3) / 4);
    Image image(width, height);
    std::atomic<uint64_t> fragments{0}, covered{0};
    std::atomic<bool> overflow{false};

    // Rays in 4 x 4 pixel packets, traced together by Embree (as the audit does).
    ParallelForChunks<uint64_t>(0, packets, 4, [&](uint64_t lo, uint64_t hi) {
      std::vector<uint32_t> hit_faces[16];
      std::vector<uint32_t>* hit_lists[16];
      for (int k = 0; k < 16; ++k) hit_lists[k] = &hit_faces[k];
      std::vector<uint32_t> candidates, extra;
      std::vector<std::pair<uint32_t, int>> walk;
      std::vector<Segment> segments;
      uint64_t c_fragments = 0, c_covered = 0;
      for (uint64_t packet = lo; packet < hi; ++packet) {
        const uint32_t x0 = uint32_t(packet % tiles_x * 4), y0 = uint32_t(packet / tiles_x * 4);
        uint32_t px[16], py[16];
        float org[16][3], dir[16][3];
        int m = 0;
        for (uint32_t y = y0; y < std::min(y0 + 4, height); ++y)
          for (uint32_t x = x0; x < std::min(x0 + 4, width); ++x) {
            const Vec3 d = frame.Direction(double(x) + 0.5, double(y) + 0.5, width, height);
            const double dn = Length(d);
            // Float rays start a little behind the eye, so faces through the eye are met.
            for (int j = 0; j < 3; ++j) {
              dir[m][j] = static_cast<float>(d[j]);
              org[m][j] = static_cast<float>(-backoff * d[j] / dn);
            }
            hit_faces[m].clear();
            px[m] = x, py[m] = y;
            ++m;
          }
        if (!scene.value()->CollectHits16(m, org, dir, hit_lists)) {
          overflow = true;
          return;
        }
        for (int k = 0; k < m; ++k) {
          candidates.assign(eye_cells.begin(), eye_cells.end());
          for (uint32_t f : hit_faces[k])
            for (int side = 0; side < 2; ++side)
              if (const uint32_t cell = im.faces.cell[2 * size_t(f) + side]; cell != kNoCell)
                candidates.push_back(cell);
          std::sort(candidates.begin(), candidates.end());
          candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());

          const Vec3 d = frame.Direction(double(px[k]) + 0.5, double(py[k]) + 0.5, width, height);
          segments.clear();
          // Faces to walk across (ClipWorld's `walk`): entry and exit faces, all of them
          // where the ray passes a cell's edge or vertex, and tie faces.
          walk.clear();
          auto clip = [&](uint32_t t) {
            Segment sg;
            uint32_t faces = 0;
            if (ClipWorld(mesh, scalar, per_tet, eye, d, t, &sg, &faces)) {
              segments.push_back(sg);
              if (sg.k_in >= 0) faces |= 1u << sg.k_in;
              if (sg.k_out >= 0) faces |= 1u << sg.k_out;
            }
            for (int f = 0; f < 4; ++f)
              if (faces >> f & 1) walk.push_back({t, f});
          };
          for (uint32_t t : candidates) clip(t);
          // Embree's float rays may miss the faces of a cell the exact ray crosses near an
          // edge: walk across every segment's entry and exit faces to neighbours not yet
          // clipped, until the chains close.
          for (size_t done = 0; done < walk.size();) {
            extra.clear();
            const size_t end = walk.size();
            for (size_t i = done; i < end; ++i) {
              const auto [t, kk] = walk[i];
              const uint32_t f = im.faces.tet_face[4 * size_t(t) + kk];
              const uint32_t* cells = &im.faces.cell[2 * size_t(f)];
              const uint32_t other = cells[0] == t ? cells[1] : cells[0];
              if (other != kNoCell &&
                  !std::binary_search(candidates.begin(), candidates.end(), other))
                extra.push_back(other);
            }
            std::sort(extra.begin(), extra.end());
            extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
            done = end;
            for (uint32_t t : extra) clip(t);
            candidates.insert(candidates.end(), extra.begin(), extra.end());
            std::sort(candidates.begin(), candidates.end());
          }
          std::sort(segments.begin(), segments.end(), [](const Segment& a, const Segment& b) {
            if (a.t_in != b.t_in) return a.t_in < b.t_in;
            if (a.t_out != b.t_out) return a.t_out < b.t_out;
            return a.tet < b.tet;
          });
          // Front to back in double: acc += (1 - acc.a) * src.
          double acc[4] = {0, 0, 0, 0}, src[4];
          for (const Segment& sg : segments) {
            if (acc[3] >= 1 - 1e-12) break;
            IntegrateSegment(tf, knots, sg, src);
            const double keep = 1 - acc[3];
            for (int j = 0; j < 4; ++j) acc[j] += keep * src[j];
          }
          float* o = image.pixel(px[k], py[k]);
          const double keep = 1 - acc[3];
          for (int j = 0; j < 4; ++j) o[j] = float(acc[j] + keep * bg[j]);
          c_fragments += segments.size();
          c_covered += !segments.empty();
        }
      }
      fragments += c_fragments;
      covered += c_covered;
    });
    if (overflow) throw std::bad_alloc();
    if (stats) {
      *stats = RenderStats();
      stats->pixels = image.num_pixels();
      stats->cell_fragments = fragments;
      stats->covered_pixels = covered;
      stats->render_ms = timer.ms();
    }
    return image;
  } catch (const std::bad_alloc&) {
    return Status::Error("reference render of " + mesh.source + " at " + std::to_string(cam.width) +
                         "x" + std::to_string(cam.height) + ": out of memory");
  }
}

}  // namespace xmpvo

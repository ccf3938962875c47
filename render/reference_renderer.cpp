#include "render/reference_renderer.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <new>

#include "engine/audit/face_scene.h"
#include "engine/audit/point_location.h"
#include "engine/util/parallel.h"
#include "engine/util/timer.h"
#include "render/scalar_source.h"
#include "render/tet_ray.h"

namespace xmpvo {

namespace {

struct Segment {
  double t_in, t_out;
  uint32_t tet;
  float s_front, s_back;
  float length;
  int k_in, k_out;  // entry and exit faces (-1: none)
};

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

    const RayFrame rf(cam, frame);
    const float* scalar = settings.scalar->values.data();
    const TransferFunction& tf = *settings.transfer;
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
      std::vector<Segment> segments;
      TetClip c;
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

          const double sx = rf.Sx(px[k]), sy = rf.Sy(py[k]);
          const double len = RayFrame::LengthFactor(sx, sy);
          segments.clear();
          auto clip = [&](uint32_t t) {
            MakeTetClip(mesh, scalar, rf, t, &c);
            Segment sg;
            if (!ClipRayFaces(c, sx, sy, &sg.t_in, &sg.t_out, &sg.k_in, &sg.k_out)) return;
            sg.tet = t;
            sg.s_front = ScalarAt(c, sx, sy, sg.t_in);
            sg.s_back = ScalarAt(c, sx, sy, sg.t_out);
            sg.length = static_cast<float>((sg.t_out - sg.t_in) * len);
            segments.push_back(sg);
          };
          for (uint32_t t : candidates) clip(t);
          // Embree's float rays may miss the faces of a cell the exact ray crosses near an
          // edge: walk across every segment's entry and exit faces to neighbours not yet
          // clipped, until the chains close.
          for (size_t done = 0; done < segments.size();) {
            extra.clear();
            const size_t end = segments.size();
            for (size_t i = done; i < end; ++i)
              for (int kk : {segments[i].k_in, segments[i].k_out}) {
                if (kk < 0) continue;
                const uint32_t t = segments[i].tet;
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
          // Front to back: acc += (1 - acc.a) * src.
          float acc[4] = {0, 0, 0, 0};
          for (const Segment& s : segments) {
            const Rgba src = tf.Integrate(s.s_front, s.s_back, s.length);
            const float keep = 1.0f - acc[3];
            for (int j = 0; j < 4; ++j) acc[j] += keep * src[j];
          }
          float* o = image.pixel(px[k], py[k]);
          const float keep = 1.0f - acc[3];
          for (int j = 0; j < 4; ++j) o[j] = acc[j] + keep * bg[j];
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

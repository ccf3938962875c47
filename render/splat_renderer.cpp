#include "render/splat_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <new>
#include <string>

#include "engine/util/parallel.h"
#include "engine/util/timer.h"
#include "render/tet_ray.h"

namespace xmpvo {

namespace {

constexpr uint32_t kTile = 32;        // pixels per tile side: a tile's buffers fit in L1
constexpr size_t kBinChunk = 16384;   // order entries per binning chunk (fixed: deterministic)
constexpr uint32_t kMaxSide = 65535;  // tile and pixel boxes are 16-bit

// A cell's conservative footprint: pixel-centre rows and columns [x0, x1] x [y0, y1]
// (empty when x0 > x1 or y0 > y1), and its projected vertices when all lie in front of the
// eye (`bounded`); a cell crossing the eye's plane projects to an unbounded region, clamped
// to the image.
struct Footprint {
  int x0, x1, y0, y1;
  bool bounded;
  double px[4], py[4];
};

// Margin in pixels around projected coordinates: the clip decides exactly, so this only
// needs to cover the rounding of the projection.
double Margin(double a) { return 1e-6 + 1e-9 * std::abs(a); }

// Pixel-centre indices i with i + 0.5 in [lo, hi], clamped to [0, n - 1].
void CentreRange(double lo, double hi, uint32_t n, int* i0, int* i1) {
  const double a = std::ceil(std::clamp(lo - 0.5, -1.0, double(n)));
  const double b = std::floor(std::clamp(hi - 0.5, -1.0, double(n)));
  *i0 = std::max(0, int(a));
  *i1 = std::min(int(n) - 1, int(b));
}

bool ComputeFootprint(const double (&q)[4][3], const RayFrame& rf, Footprint* fp) {
  const double hx = rf.width / 2.0, hy = rf.height / 2.0;
  const double kx = hx / rf.frame.tan_half_x, ky = hy / rf.frame.tan_half_y;
  int positive = 0;
  for (int k = 0; k < 4; ++k) positive += q[k][2] > 0;
  if (positive == 0) return false;  // behind the eye's plane: no ray with t > 0 meets it
  const double inf = std::numeric_limits<double>::infinity();
  double xl = inf, xr = -inf, yl = inf, yr = -inf;
  fp->bounded = positive == 4;
  for (int k = 0; k < 4; ++k) {
    if (!(q[k][2] > 0)) continue;
    const double px = hx + kx * (q[k][0] / q[k][2]);
    const double py = hy - ky * (q[k][1] / q[k][2]);
    fp->px[k] = px, fp->py[k] = py;
    xl = std::min(xl, px), xr = std::max(xr, px), yl = std::min(yl, py), yr = std::max(yr, py);
  }
  if (!fp->bounded) {
    // Where an edge crosses the eye's plane the projection runs off to infinity, on the
    // side of that crossing point (both sides when it lies (nearly) on the view axis).
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const double zi = q[i][2], zj = q[j][2];
        if (!(zi > 0) || zj > 0) continue;
        const double w = zi / (zi - zj);
        const double x0 = q[i][0] + (q[j][0] - q[i][0]) * w;
        const double y0 = q[i][1] + (q[j][1] - q[i][1]) * w;
        const double tol = 1e-9 * (std::abs(q[i][0]) + std::abs(q[j][0]) + std::abs(q[i][1]) +
                                   std::abs(q[j][1]) + zi - zj);
        if (x0 >= -tol) xr = inf;
        if (x0 <= tol) xl = -inf;
        if (y0 >= -tol) yl = -inf;  // up in the camera is up (smaller y) in the image
        if (y0 <= tol) yr = inf;
      }
  }
  CentreRange(xl - Margin(xl), xr + Margin(xr), rf.width, &fp->x0, &fp->x1);
  CentreRange(yl - Margin(yl), yr + Margin(yr), rf.height, &fp->y0, &fp->y1);
  return fp->x0 <= fp->x1 && fp->y0 <= fp->y1;
}

// The columns of row y (pixel centre y + 0.5) that a bounded footprint may cover: the
// projected tet is the convex hull of its 4 projected vertices, whose intersection with a
// line is spanned by that line's crossings of the 6 vertex pairs.
void RowSpan(const Footprint& fp, uint32_t y, uint32_t width, int* x0, int* x1) {
  if (!fp.bounded) {
    *x0 = fp.x0, *x1 = fp.x1;
    return;
  }
  const double ylo = std::min({fp.py[0], fp.py[1], fp.py[2], fp.py[3]});
  const double yhi = std::max({fp.py[0], fp.py[1], fp.py[2], fp.py[3]});
  const double yc = std::clamp(double(y) + 0.5, ylo, yhi);
  double xl = std::numeric_limits<double>::infinity(), xr = -xl;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) {
      const double ya = fp.py[a], yb = fp.py[b];
      if (!((ya <= yc && yc <= yb) || (yb <= yc && yc <= ya))) continue;
      double xa = fp.px[a], xb = fp.px[b];
      if (ya != yb) xa = xb = xa + (yc - ya) * (xb - xa) / (yb - ya);
      xl = std::min({xl, xa, xb}), xr = std::max({xr, xa, xb});
    }
  CentreRange(xl - Margin(xl), xr + Margin(xr), width, x0, x1);
  *x0 = std::max(*x0, fp.x0), *x1 = std::min(*x1, fp.x1);
}

struct TileRange {
  uint16_t x0, x1, y0, y1;  // inclusive; x0 > x1 when the cell covers no pixel
};

}  // namespace

Result<Image> RenderSplat(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                          const RenderSettings& settings, RenderStats* stats) {
  Timer timer;
  CameraFrame frame;
  if (Status st = CheckRenderSettings(mesh, settings, "splat render", &frame); !st.ok()) return st;
  const Camera& cam = settings.camera;
  if (cam.width > kMaxSide || cam.height > kMaxSide)
    return Status::Error("splat render: image " + std::to_string(cam.width) + "x" +
                         std::to_string(cam.height) + " is larger than " +
                         std::to_string(kMaxSide) + " pixels per side");
  const uint32_t nt = mesh.num_tets();
  const size_t n = order_tets.size();
  try {
    {
      std::vector<uint8_t> seen(nt, 0);
      for (size_t i = 0; i < n; ++i) {
        const uint32_t t = order_tets[i];
        if (t >= nt)
          return Status::Error("splat render: order entry " + std::to_string(i) + " is tet " +
                               std::to_string(t) + " but " + mesh.source + " has " +
                               std::to_string(nt) + " tets");
        if (seen[t])
          return Status::Error("splat render: tet " + std::to_string(t) + " (input cell " +
                               std::to_string(mesh.tet_input[t]) +
                               ") is listed twice in the order (second time at entry " +
                               std::to_string(i) + ")");
        seen[t] = 1;
      }
    }
    const RayFrame rf(cam, frame);
    const float* scalar = settings.scalar->values.data();
    const TransferFunction& tf = *settings.transfer;
    const uint32_t tiles_x = (cam.width + kTile - 1) / kTile;
    const uint32_t tiles_y = (cam.height + kTile - 1) / kTile;
    const size_t num_tiles = size_t(tiles_x) * tiles_y;

    // Binning, deterministic for any thread count: per chunk of the order, count the cells
    // of each tile; prefix sums over (tile, chunk) give every chunk its slots in each tile's
    // list, which it fills in order.
    const size_t chunks = (n + kBinChunk - 1) / kBinChunk;
    // Big per-frame buffers are left uninitialized (default-initialized PODs) so that their
    // pages are first touched by the parallel loops that fill them, not zeroed by one thread
    // (~16 us per 4 KiB page on this VM).
    std::unique_ptr<TileRange[]> range(new TileRange[n]);
    std::vector<uint32_t> counts(chunks * num_tiles, 0);
    ParallelFor<size_t>(0, chunks, 1, [&](size_t chunk) {
      uint32_t* count = &counts[chunk * num_tiles];
      double q[4][3];
      Footprint fp;
      for (size_t i = chunk * kBinChunk; i < std::min(n, (chunk + 1) * kBinChunk); ++i) {
        const uint32_t* v = mesh.tet(order_tets[i]);
        for (int k = 0; k < 4; ++k) rf.ToCamera(mesh.position(v[k]), q[k]);
        if (!ComputeFootprint(q, rf, &fp)) {
          range[i] = {1, 0, 1, 0};
          continue;
        }
        const TileRange r = {uint16_t(fp.x0 / kTile), uint16_t(fp.x1 / kTile),
                             uint16_t(fp.y0 / kTile), uint16_t(fp.y1 / kTile)};
        range[i] = r;
        for (uint32_t ty = r.y0; ty <= r.y1; ++ty)
          for (uint32_t tx = r.x0; tx <= r.x1; ++tx) ++count[size_t(ty) * tiles_x + tx];
      }
    });
    std::vector<uint64_t> tile_begin(num_tiles + 1, 0);
    {
      uint64_t total = 0;
      for (size_t tile = 0; tile < num_tiles; ++tile) {
        tile_begin[tile] = total;
        for (size_t chunk = 0; chunk < chunks; ++chunk) {
          const uint32_t c = counts[chunk * num_tiles + tile];
          counts[chunk * num_tiles + tile] = static_cast<uint32_t>(total - tile_begin[tile]);
          total += c;
        }
      }
      tile_begin[num_tiles] = total;
    }
    std::unique_ptr<uint32_t[]> list(new uint32_t[tile_begin[num_tiles]]);
    ParallelFor<size_t>(0, chunks, 1, [&](size_t chunk) {
      uint32_t* cursor = &counts[chunk * num_tiles];
      for (size_t i = chunk * kBinChunk; i < std::min(n, (chunk + 1) * kBinChunk); ++i) {
        const TileRange r = range[i];
        if (r.x0 > r.x1) continue;
        for (uint32_t ty = r.y0; ty <= r.y1; ++ty)
          for (uint32_t tx = r.x0; tx <= r.x1; ++tx) {
            const size_t tile = size_t(ty) * tiles_x + tx;
            list[tile_begin[tile] + cursor[tile]++] = static_cast<uint32_t>(i);
          }
      }
    });
    range.reset();
    counts = {};

    // Tiles composite their lists back to front, independently.
    Image image(cam.width, cam.height);
    std::vector<uint64_t> tile_fragments(num_tiles, 0), tile_covered(num_tiles, 0);
    const std::array<float, 4> bg = settings.background;
    ParallelForChunks<size_t>(0, num_tiles, 1, [&](size_t tlo, size_t thi) {
      std::vector<float> buf(kTile * kTile * 4);
      std::vector<double> len(kTile * kTile);
      std::vector<uint8_t> hit(kTile * kTile);
      double sxs[kTile], sys[kTile];
      TetClip c;
      Footprint fp;
      for (size_t tile = tlo; tile < thi; ++tile) {
        const uint32_t tx = uint32_t(tile % tiles_x), ty = uint32_t(tile / tiles_x);
        const uint32_t X0 = tx * kTile, Y0 = ty * kTile;
        const uint32_t X1 = std::min(X0 + kTile, cam.width), Y1 = std::min(Y0 + kTile, cam.height);
        std::fill(buf.begin(), buf.end(), 0.0f);
        std::fill(hit.begin(), hit.end(), uint8_t(0));
        for (uint32_t x = X0; x < X1; ++x) sxs[x - X0] = rf.Sx(x);
        for (uint32_t y = Y0; y < Y1; ++y) sys[y - Y0] = rf.Sy(y);
        for (uint32_t y = Y0; y < Y1; ++y)
          for (uint32_t x = X0; x < X1; ++x)
            len[(y - Y0) * kTile + (x - X0)] = RayFrame::LengthFactor(sxs[x - X0], sys[y - Y0]);
        uint64_t fragments = 0;
        for (uint64_t e = tile_begin[tile]; e < tile_begin[tile + 1]; ++e) {
          MakeTetClip(mesh, scalar, settings.scalar->per_tet, rf, order_tets[list[e]], &c);
          if (!ComputeFootprint(c.q, rf, &fp)) continue;
          const int ry0 = std::max<int>(fp.y0, int(Y0)), ry1 = std::min<int>(fp.y1, int(Y1) - 1);
          for (int y = ry0; y <= ry1; ++y) {
            int x0, x1;
            RowSpan(fp, uint32_t(y), cam.width, &x0, &x1);
            x0 = std::max(x0, int(X0)), x1 = std::min(x1, int(X1) - 1);
            const double sy = sys[y - Y0];
            for (int x = x0; x <= x1; ++x) {
              const double sx = sxs[x - X0];
              double t_in, t_out;
              if (!ClipRay(c, rf, sx, sy, &t_in, &t_out)) continue;
              const size_t p = size_t(y - Y0) * kTile + size_t(x - X0);
              const Rgba src = tf.Integrate(ScalarAt(c, sx, sy, t_in), ScalarAt(c, sx, sy, t_out),
                                            static_cast<float>((t_out - t_in) * len[p]));
              float* d = &buf[4 * p];
              const float keep = 1.0f - src[3];
              for (int k = 0; k < 4; ++k) d[k] = src[k] + keep * d[k];
              hit[p] = 1;
              ++fragments;
            }
          }
        }
        uint64_t covered = 0;
        for (uint32_t y = Y0; y < Y1; ++y)
          for (uint32_t x = X0; x < X1; ++x) {
            const size_t p = size_t(y - Y0) * kTile + (x - X0);
            const float* s = &buf[4 * p];
            float* o = image.pixel(x, y);
            const float keep = 1.0f - s[3];
            for (int k = 0; k < 4; ++k) o[k] = s[k] + keep * bg[k];
            covered += hit[p];
          }
        tile_fragments[tile] = fragments;
        tile_covered[tile] = covered;
      }
    });
    if (stats) {
      *stats = RenderStats();
      stats->pixels = image.num_pixels();
      for (size_t tile = 0; tile < num_tiles; ++tile) {
        stats->cell_fragments += tile_fragments[tile];
        stats->covered_pixels += tile_covered[tile];
      }
      stats->render_ms = timer.ms();
    }
    return image;
  } catch (const std::bad_alloc&) {
    return Status::Error("splat render of " + mesh.source + " at " + std::to_string(cam.width) +
                         "x" + std::to_string(cam.height) + ": out of memory");
  }
}

}  // namespace xmpvo

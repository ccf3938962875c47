// The splat compositor (cell projection): composites the cells of an order back to front.
// For each cell, every pixel centre inside its projected footprint gets the exact ray
// segment through the tet (entry and exit from its four face planes, clipped to t >= 0
// so the cell containing the eye counts from the eye), the scalar at both ends (linear in
// the tet), and the segment's colour from TransferFunction::Integrate (the exact integral
// of the model, within 2e-7), composited over what lies behind it:
// dst = src + (1 - src.a) * dst, premultiplied; the background goes under at the end.
// Segments come from render/tet_ray.h: each point of a ray belongs to one cell, also for
// rays lying in shared faces (the tie rule there).
//
// Footprint: the bounding box of the 4 projected vertices, and per row the span of their
// convex hull (so few pixel tests miss); a cell crossing the eye's plane projects to an
// unbounded region, clamped to the image on the sides where its edges cross that plane.
//
// Parallel over 32 x 32 pixel tiles: the order is cut into fixed chunks; each chunk counts
// its cells per tile, prefix sums over (tile, chunk) give every chunk its slots in each
// tile's list, and the chunks fill them in order. Tiles then composite their lists
// independently. Nothing depends on the thread count, so the image is bit-identical for
// any number of threads (tested for 1 and 2). Memory per frame: 8 bytes per order entry
// (tile ranges) and 4 per (cell, tile) pair, besides the image.
//
// Precision: planes, depths and scalars in double; colours and compositing in float. The
// reference ray caster shares neither the segments nor the integration (only
// TransferFunction::Evaluate), so their difference is a real error bound: with an exact
// (xmpvo) order at most kSplatTolerance per channel, measured 1.2e-7 .. 3e-6 on the test
// scenes (builtin box, cheese, rings at 20k cells, spx, t5_voids_50k; eye outside, in a
// cell, in a void, on grid vertices, edges and faces; translucent to opaque) and 1.2e-5
// on builtin:box,cells=10000 at 640 x 360 from the integer eye -40,11,10. What grows
// with the fragments per pixel is the float compositing rounding (~1e-8 per fragment).
// A centroid order on cheese at 20k cells differs by 4.9e-3.
//
// Cost, 1280 x 720, eye outside unless said (2-core VM, quiet moments; best of 2-3 runs):
//   builtin:cheese,cells=1000000  49M fragments   1 thread 2.3 s   2 threads 1.37 s
//   builtin:box,cells=1000000     54M fragments   1 thread 3.0 s   2 threads 1.58 s
//   cheese, eye inside the mesh  147M fragments   1 thread 6.3 s   2 threads 3.1 s
// i.e. ~45 ns per fragment, about half of it in TransferFunction::Integrate; CPU time is
// the same for 1 and 2 threads (it scales with the cores).
#pragma once

#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"
#include "render/image.h"
#include "render/render_settings.h"

namespace xmpvo {

// Max abs difference per channel between RenderSplat with an exact order and the
// ReferenceRenderer, for up to ~200 fragments per pixel: the splat's integration error
// (<= 2e-7 per fragment, bounded by the transmittance-weighted sum) and float compositing
// (~1e-8 per fragment) plus the reference's estimated 1e-8 per fragment, with margin
// (tests/splat_renderer_test.cpp checks it; see the measured values above).
inline constexpr double kSplatTolerance = 3e-5;

// `order_tets`: tet indices, back to front (cells may be missing, e.g. culled to the
// frustum; each at most once). Fails on an unusable camera (or one over 65535 pixels a
// side), a scalar that does not fit the mesh, or a bad order (an entry out of range or
// repeated: the message names it).
Result<Image> RenderSplat(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                          const RenderSettings& settings, RenderStats* stats);

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
// The splat compositor (cell projection): composites the cells of an order front to back.
// For each cell, every pixel centre inside its projected footprint gets the exact ray
// segment through the tet (entry and exit from its four face planes, clipped to t >= 0
// so the cell containing the eye counts from the eye), the scalar at both ends (linear in
// the tet, or constant with ScalarSource::per_tet), and the segment's colour and opacity
// (the exact integral of the model, see TransferFunction::Integrate), composited under
// what lies in front of it: C += T c, T *= 1 - a, premultiplied; the background goes
// under at the end (out = C + T bg, alpha 1 - T + T bg.a). Segments come from
// render/tet_ray.h: each point of a ray belongs to one cell, also for rays lying in shared
// faces (the tie rule there).
//
// Modelling no more than the frame needs:
// - early termination: a pixel stops once T < RenderSettings::min_transmittance (what lies
//   behind could change each channel by less than T: it adds at most T per channel and
//   scales the background by T); a tile stops walking its list once all its pixels have,
//   and skips a cell whose footprint box (kept from binning) holds terminated pixels only
//   (one mask per tile row) before building its clip;
// - empty cells: a cell whose vertex scalars span a range of zero opacity (exactly,
//   TransferFunction::ZeroOpacityOn) is dropped at binning, and a tile no cell covers is
//   background only.
// RenderStats counts them: terminated_pixels, skipped_fragments (candidate pixels, see
// RowColumns in the .cpp, not integrated because their pixel had terminated; for a cell
// whose footprint box in the tile holds terminated pixels only, which is then skipped
// before its clip is built, and for those a finished tile no longer walks, the pixels of
// that box) and empty_cells.
//
// Footprint: the bounding box of the 4 projected vertices, and per row the span of their
// convex hull (for footprints wider than one vector step); a cell crossing the eye's plane
// projects to an unbounded region, clamped to the image on the sides where its edges cross
// that plane.
//
// Parallel over 32 x 32 pixel tiles: the order is cut into fixed chunks; each chunk counts
// its cells per tile, prefix sums over (tile, chunk) give every chunk its slots in each
// tile's list, and the chunks fill them in order. Tiles then composite their lists
// (reversed: front first) independently. Nothing depends on the thread count, so the image
// and the counters are bit-identical for any number of threads (tested for 1 and 2).
// Memory per frame: 8 bytes per order entry (footprint boxes in pixels) and 4
// per (cell, tile) pair, 4 per (chunk, tile) count, besides the image (16 bytes per pixel)
// and ~31 KiB of tile buffers per worker.
//
// Kernel (per cell and tile; CompositeCell, AVX2 or SSE2 chosen at run time by
// target_clones): per row, 8 pixels per step, the clip and the scalars in double, 4 lanes
// at a time, with exactly the operations and rounding of ClipRay and ScalarAt (no FMA in
// either clone), so segments and ownership are the scalar code's; eye-plane faces keep
// their exact path (ClipRayOnEyePlanes per lane). The cell's fragments queue up across its
// rows, split at the transfer function's control points they cross (TransferFunction::
// PiecesOn, up to 16 pieces per cell), where 1 - a halves in a part whose own 1 - a varies
// by more than a factor 2, and, where the part's largest extinction (at its ends, or the
// piece's) allows an optical depth above 1, into equal parts of depth < 0.9; the parts (each in one piece:
// exact for the model when composited in turn) are integrated 8 at a time in float by
// SegmentIntegral8 (render/segment_integral.h). Cells spanning more pieces, and any part
// it hands back, go to the scalar Integrate. Float is enough there: every quantity is
// accurate in absolute terms, and the image's error is the transmittance-weighted sum of
// the segments' (tested). Parts in a piece of zero opacity throughout (b = 1 at both
// nodes) add exactly nothing and are dropped before the queue (their fragment still counts
// and covers its pixel). A cell inside one piece whose step of 8 pixels has at least 4
// unsplit segments integrates and composites them with lane = pixel, skipping the queue
// (the same operations per segment: the same bits).
//
// Precision: planes, depths and scalars in double; colours and compositing in float. The
// reference ray caster shares neither the segments nor the integration (only
// TransferFunction::Evaluate), so their difference is a real error bound: with an exact
// (xmpvo) order at most kSplatTolerance per channel (tests/splat_renderer_test.cpp; the
// measured values are in its output and the README). What grows with the fragments per
// pixel is the float compositing rounding (~1e-8 per fragment). The cost per fragment,
// measured against the baseline, is in the README's performance section.
#pragma once

#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"
#include "render/image.h"
#include "render/render_settings.h"

namespace xmpvo {

// Max abs difference per channel between RenderSplat with an exact order and the
// ReferenceRenderer, for up to ~200 fragments per pixel: the splat's integration error
// (<= 2e-7 per fragment, bounded by the transmittance-weighted sum), float compositing
// (~1e-8 per fragment) and early termination (< min_transmittance, default 1e-5) plus the
// reference's estimated 1e-8 per fragment, with margin
// (tests/splat_renderer_test.cpp checks it; see the measured values above).
inline constexpr double kSplatTolerance = 3e-5;

// `order_tets`: tet indices, back to front (composited in reverse) (cells may be missing, e.g. culled to the
// frustum; each at most once). Fails on an unusable camera (or one over 65535 pixels a
// side), a scalar that does not fit the mesh, or a bad order (an entry out of range or
// repeated: the message names it).
Result<Image> RenderSplat(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                          const RenderSettings& settings, RenderStats* stats);

}  // namespace xmpvo

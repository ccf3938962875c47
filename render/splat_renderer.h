// The splat compositor (cell projection): composites the cells of an order back to front.
// For each cell, every pixel centre inside its projected footprint gets the exact ray
// segment through the tet (entry and exit from its four face planes, clipped to t >= 0
// so the cell containing the eye counts from the eye), the scalar at both ends (linear in
// the tet), and the segment's colour from TransferFunction::Integrate, composited over
// what lies behind it. Parallel over screen tiles: cells are binned to the tiles their
// footprint touches, in order, and tiles composite independently, so the image is
// identical for any thread count.
#pragma once

#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"
#include "render/image.h"
#include "render/render_settings.h"

namespace xmpvo {

// `order_tets`: tet indices, back to front (cells may be missing, e.g. culled to the
// frustum; each at most once). Fails on an unusable camera or a bad order.
Result<Image> RenderSplat(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                          const RenderSettings& settings, RenderStats* stats);

}  // namespace xmpvo

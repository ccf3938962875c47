// SPDX-License-Identifier: Apache-2.0
// What both renderers need besides the mesh: the camera, the resolved scalar and transfer
// function, and the background. Compositing is back to front with premultiplied alpha;
// the background goes under the volume last: out = vol + (1 - vol.a) * background.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"
#include "render/scalar_source.h"
#include "render/transfer_function.h"

namespace xmpvo {

struct RenderSettings {
  Camera camera;
  const ScalarSource* scalar = nullptr;         // must outlive the render
  const TransferFunction* transfer = nullptr;   // must outlive the render
  std::array<float, 4> background{0, 0, 0, 0};  // premultiplied RGBA
  // The splat compositor stops integrating a pixel once its transmittance falls below this
  // (front to back): what lies behind could change each channel by less than it (the rest
  // of the ray adds at most T * 1 and the background under it is scaled by T). The default
  // keeps that far below one 8-bit step (1/255 ~ 4e-3) and below kSplatTolerance, so images
  // still match the reference within it; 0 disables termination. In [0, 1).
  double min_transmittance = kDefaultMinTransmittance;
  static constexpr double kDefaultMinTransmittance = 1e-5;
};

struct RenderStats {
  uint64_t pixels = 0;          // width * height
  uint64_t cell_fragments = 0;  // (cell, pixel) pairs with a non-empty segment
  uint64_t covered_pixels = 0;  // pixels with at least one fragment
  // Work the compositor did not do because it could not change the image (issue #15):
  uint64_t terminated_pixels = 0;   // pixels whose compositing stopped at the transmittance bound
  uint64_t skipped_fragments = 0;   // (cell, pixel) candidates not integrated behind such pixels
  uint64_t empty_cells = 0;         // cells skipped: zero opacity over their scalar range
  double render_ms = 0;
};

// What both renderers check first: a usable camera with a finite eye (its frame goes to
// `frame`), a scalar with one value per vertex of `mesh` (per tet when it is per_tet), a
// transfer function, and a finite background. Errors start with `what` (e.g. "splat render").
Status CheckRenderSettings(const TetMesh& mesh, const RenderSettings& settings,
                           const std::string& what, CameraFrame* frame);

}  // namespace xmpvo

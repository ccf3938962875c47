// SPDX-License-Identifier: Apache-2.0
// The reference ray caster: independent of any order, and of the splat's geometry and
// integration. For each pixel, Embree collects every face the ray hits
// (engine/audit/face_scene.h, eye-relative float rays in 4 x 4 packets, starting slightly
// behind the eye as the audit's do); every cell on either side of a hit face, and the
// cells containing the eye (exact point location, engine/audit/point_location.h), is
// clipped against the ray in double precision in world coordinates by its barycentric
// coordinates (its own code, not the splat's render/tet_ray.h; exact predicates decide the
// signs the floats cannot, with the same ownership rule: a ray lying in a face shared by
// two cells belongs to one). Because the float rays can miss a face the exact ray crosses
// near an edge, the caster then walks across the entry and exit face of every segment
// found to neighbours not yet clipped, until the chain of cells closes. The segments are
// sorted by t_in (ties: t_out, then tet index) and composited front to back in double.
//
// Integration, its own: it shares with the splat only TransferFunction::Evaluate (the
// model at one scalar value) and the control points' scalars (ControlScalars: where the
// model's slope changes). Each segment is first cut where its scalar crosses a control
// point, so that the integrand is smooth on every piece (without the cut, a narrow opacity
// peak between zero-opacity stretches can fall between all the samples of the first rules,
// which then agree on 0). Each piece is cut into n equal slabs, each of its
// midpoint's sigma and colour composited exactly; n doubles from 2 until two successive
// results differ by at most 3e-8 per channel (the rule converges as 1 / n^2, so the
// estimated error of the last is <= 1e-8 per piece; at most 16384 slabs; a tolerance of
// 1e-7 starting from 1 slab was fooled, 5.8e-5 off). Error bound of a pixel: the sum of
// its pieces' errors, <= 1e-8 per piece on the ray (each channel; an estimate, not a
// proof, checked against closed forms and a NumPy caster in the tests), far below 1/255,
// so that `--compare-reference` measures the splat's real error (its integration, its
// ownership of shared faces, its order).
//
// Cost: Create pairs the faces; Render is far slower than the splat, mostly the adaptive
// integration: a reference, not a renderer (figures: docs/design-notes.md).
#pragma once

#include <memory>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"
#include "render/image.h"
#include "render/render_settings.h"

namespace xmpvo {

class ReferenceRenderer {
 public:
  // Builds the face scene once; `mesh` must outlive the renderer.
  static Result<ReferenceRenderer> Create(const TetMesh& mesh);
  // Thread-safe for concurrent calls.
  Result<Image> Render(const RenderSettings& settings, RenderStats* stats) const;

  ReferenceRenderer(ReferenceRenderer&&) noexcept;
  ReferenceRenderer& operator=(ReferenceRenderer&&) noexcept;
  ~ReferenceRenderer();

 private:
  struct Impl;
  explicit ReferenceRenderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace xmpvo

// The reference ray caster: independent of any order. For each pixel, Embree collects
// every face the ray hits (engine/audit/face_scene.h, eye-relative float rays in 4 x 4
// packets, starting slightly behind the eye as the audit's do); every cell on either side
// of a hit face, and the cells containing the eye (exact point location,
// engine/audit/point_location.h), is clipped against the ray in double precision by its
// four face planes (render/tet_ray.h, the splat's code). Because the float rays can miss
// a face the exact ray crosses near an edge, the caster then walks across the entry and
// exit face of every segment found to neighbours not yet clipped, until the chain of cells
// closes. The non-empty segments are sorted by t_in (ties: t_out, then tet index) and
// integrated with the same TransferFunction::Integrate as the splat, front to back, the
// background under.
//
// Cost (builtin:cheese,cells=1000000, 1280 x 720, eye outside, 49M fragments, 2-core VM):
// Create ~0.3-0.8 s (face pairing); Render ~12 s of CPU (13 s with 1 thread, ~7 s with
// 2), about 250 ns per fragment: a reference, not a renderer.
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

// The reference ray caster: independent of any order. For each pixel, Embree collects
// every face the ray hits (engine/audit/face_scene.h); every cell on either side of a hit
// face (and the cells containing the eye) is clipped against the ray in double precision
// by its four face planes, the non-empty segments are sorted by distance, and integrated
// with the same TransferFunction::Integrate as the splat compositor, front to back.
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

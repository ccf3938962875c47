// SPDX-License-Identifier: Apache-2.0
#include "render/render_settings.h"

#include <cmath>

namespace xmpvo {

Status CheckRenderSettings(const TetMesh& mesh, const RenderSettings& settings,
                           const std::string& what, CameraFrame* frame) {
  const Camera& c = settings.camera;
  for (const Vec3* p : {&c.eye, &c.target, &c.up})
    for (double x : *p)
      if (!std::isfinite(x))
        return Status::Error(what + ": the camera has a non-finite eye, target or up");
  // MakeCameraFrame accepts a zero up vector (its parallel test compares 0 < 0), so the
  // frame's finiteness is checked here too.
  bool finite = true;
  if (MakeCameraFrame(c, *frame))
    for (const Vec3* v : {&frame->forward, &frame->right, &frame->up})
      for (double x : *v) finite = finite && std::isfinite(x);
  if (!finite || Length(c.up) == 0 || !MakeCameraFrame(c, *frame))
    return Status::Error(what +
                         ": unusable camera (eye equal to target, up parallel to the view "
                         "direction, field of view outside (0, 180) degrees, or an empty image)");
  if (!settings.scalar || !settings.transfer)
    return Status::Error(what + ": no scalar or no transfer function given");
  const bool per_tet = settings.scalar->per_tet;
  const uint32_t expected = per_tet ? mesh.num_tets() : mesh.num_vertices();
  if (settings.scalar->values.size() != expected)
    return Status::Error(what + ": the scalar '" + settings.scalar->name + "' has " +
                         std::to_string(settings.scalar->values.size()) + " values but " +
                         mesh.source + " has " + std::to_string(expected) +
                         (per_tet ? " tets (a per-tet scalar has one value per tet)"
                                  : " vertices"));
  if (!(settings.min_transmittance >= 0 && settings.min_transmittance < 1))
    return Status::Error(what + ": min_transmittance " + std::to_string(settings.min_transmittance) +
                         " is outside [0, 1) (0 disables early termination)");
  for (float x : settings.background)
    if (!std::isfinite(x)) return Status::Error(what + ": the background has a non-finite value");
  return Status::Ok();
}

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
// Cameras a user does not have to compute: fit a box's bounding sphere to the field of
// view, as ParaView's "reset camera" does, looking along a preset direction, then zoom
// (dolly towards the centre), azimuth (about the up axis through the centre) and elevation
// (about the camera's right axis), in that order, as ParaView's camera controls apply them.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "engine/geometry/camera.h"
#include "engine/util/status.h"

namespace xmpvo {

// The view direction (where the camera looks, ParaView's "set view direction to ..."):
// +x looks along +x from the -x side; iso looks along (-1,-1,-1) from the +x+y+z corner.
// Up is +z for the x, y and iso views, +y for the z views.
enum class ViewPreset : uint8_t { kPlusX, kMinusX, kPlusY, kMinusY, kPlusZ, kMinusZ, kIso };

// "+x" (or "x"), "-x", "+y", "-y", "+z", "-z", "iso"; the error lists them.
Result<ViewPreset> ParseViewPreset(std::string_view name);

struct CameraFraming {
  ViewPreset view = ViewPreset::kIso;
  double zoom = 1;        // > 1 moves closer (the distance is divided by it)
  double azimuth = 0;     // degrees about the up axis, counter-clockwise seen from above
  double elevation = 0;   // degrees about the right axis, positive raises the eye
  double fov_deg = 45.0;  // vertical
  uint32_t width = 640, height = 360;
};

// Fails on a zoom that is not a positive finite number, non-finite angles, a fov outside
// (0, 180) or an empty image, and on a zoom so small that the eye leaves the exact domain
// (predicates.h) or so large that it lands on the target. A box of zero size (one point) is framed as a unit sphere.
// Returns a camera whose whole bounding sphere of [lo, hi] is inside both fields of view
// (vertical and horizontal) at zoom 1.
Result<Camera> FrameBox(const std::array<double, 3>& lo, const std::array<double, 3>& hi,
                        const CameraFraming& framing);

}  // namespace xmpvo

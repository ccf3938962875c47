// SPDX-License-Identifier: Apache-2.0
#include "engine/geometry/camera_framing.h"

#include <cmath>
#include <string>

#include "engine/geometry/predicates.h"

namespace xmpvo {

namespace {

struct Preset {
  ViewPreset view;
  const char* name;
  Vec3 direction, up;
};

constexpr Preset kPresets[] = {
    {ViewPreset::kPlusX, "+x", {1, 0, 0}, {0, 0, 1}},
    {ViewPreset::kMinusX, "-x", {-1, 0, 0}, {0, 0, 1}},
    {ViewPreset::kPlusY, "+y", {0, 1, 0}, {0, 0, 1}},
    {ViewPreset::kMinusY, "-y", {0, -1, 0}, {0, 0, 1}},
    {ViewPreset::kPlusZ, "+z", {0, 0, 1}, {0, 1, 0}},
    {ViewPreset::kMinusZ, "-z", {0, 0, -1}, {0, 1, 0}},
    {ViewPreset::kIso, "iso", {-1, -1, -1}, {0, 0, 1}},
};

// Rodrigues' rotation of v about the unit axis k by `deg` degrees.
Vec3 Rotate(const Vec3& v, const Vec3& k, double deg) {
  const double a = deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  return Add(Add(Scale(v, c), Scale(Cross(k, v), s)), Scale(k, Dot(k, v) * (1 - c)));
}

}  // namespace

Result<ViewPreset> ParseViewPreset(std::string_view name) {
  for (const Preset& p : kPresets)  // "x" is "+x"
    if (name == p.name || (p.name[0] == '+' && name == p.name + 1)) return p.view;
  return Status::Error("unknown view '" + std::string(name) +
                       "': expected +x, -x, +y, -y, +z, -z or iso");
}

Result<Camera> FrameBox(const std::array<double, 3>& lo, const std::array<double, 3>& hi,
                        const CameraFraming& f) {
  if (!(f.zoom > 0) || !std::isfinite(f.zoom))
    return Status::Error("zoom " + std::to_string(f.zoom) + ": expected a positive number");
  if (!std::isfinite(f.azimuth) || !std::isfinite(f.elevation))
    return Status::Error("azimuth and elevation must be finite numbers of degrees");
  if (!(f.fov_deg > 0 && f.fov_deg < 180))
    return Status::Error("fov " + std::to_string(f.fov_deg) +
                         ": expected degrees between 0 and 180 (exclusive)");
  if (f.width == 0 || f.height == 0) return Status::Error("the image size must not be empty");
  const Preset* preset = &kPresets[0];
  for (const Preset& p : kPresets)
    if (p.view == f.view) preset = &p;
  const Vec3 centre = Scale(Add(lo, hi), 0.5);
  double radius = 0.5 * Length(Sub(hi, lo));
  if (!(radius > 0)) radius = 1;
  // The narrower of the two fields of view, so the sphere fits both.
  const double half_y = f.fov_deg * M_PI / 360.0;
  const double half_x = std::atan(std::tan(half_y) * double(f.width) / double(f.height));
  const double distance = radius / std::sin(std::min(half_y, half_x)) / f.zoom;
  Vec3 back = Scale(Normalize(preset->direction), -1.0);  // from the centre to the eye
  Vec3 up = preset->up;
  back = Rotate(back, up, f.azimuth);
  const Vec3 right = Normalize(Cross(Scale(back, -1.0), up));
  // Right-handed about `right`, a positive angle would lower the eye.
  back = Rotate(back, right, -f.elevation);
  up = Normalize(Rotate(up, right, -f.elevation));
  Camera c;
  c.target = centre;
  c.eye = Add(centre, Scale(back, distance));
  c.up = up;
  c.fov_deg = f.fov_deg;
  c.width = f.width;
  c.height = f.height;
  // The eye is input to the exact predicates like a mesh vertex: a component that rounding
  // left within 2^-250 of a plane goes onto it (as camera paths do); one a tiny zoom pushed
  // beyond 2^250 is refused rather than silently overflowing the predicates.
  const std::string zoom = "zoom " + FormatCoordinate(f.zoom);
  for (double& x : c.eye) {
    if (std::abs(x) < kMinExactCoordinate) x = 0;
    if (!InExactRange(x))
      return Status::Error(zoom + " puts the eye at " + FormatCoordinate(x) + ", which " +
                           ExactRangeProblem(x) + ", or use a larger zoom");
  }
  CameraFrame frame;
  if (!MakeCameraFrame(c, frame))
    return Status::Error(zoom + " puts the eye onto the target (the centre of the mesh's "
                         "bounding box) in double precision; use a smaller zoom");
  return c;
}

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
// A pinhole camera: eye, target, up, vertical field of view and image size. Pixel (x, y)
// has x to the right and y down, its centre at (x + 0.5, y + 0.5). Shared by the sorter
// (frustum), the audit (pixel rays) and the renderer, so all three agree on every ray.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace xmpvo {

using Vec3 = std::array<double, 3>;

inline Vec3 Sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 Add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 Scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double Dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double Length(const Vec3& a) { return std::sqrt(Dot(a, a)); }
inline Vec3 Normalize(const Vec3& a) { return Scale(a, 1.0 / Length(a)); }

struct Camera {
  Vec3 eye{0, 0, 0};
  Vec3 target{0, 0, -1};
  Vec3 up{0, 0, 1};
  double fov_deg = 45.0;  // vertical
  uint32_t width = 640, height = 360;
};

// The camera's orthonormal frame and image-plane scale, precomputed for ray generation.
struct CameraFrame {
  Vec3 forward, right, up;
  double tan_half_y = 0, tan_half_x = 0;

  // Unnormalized direction through image point (x, y) in pixels (pixel centres at +0.5).
  Vec3 Direction(double x, double y, uint32_t width, uint32_t height) const {
    const double sx = (2.0 * x / width - 1.0) * tan_half_x;
    const double sy = (1.0 - 2.0 * y / height) * tan_half_y;
    return Add(forward, Add(Scale(right, sx), Scale(up, sy)));
  }
};

// False when the camera is unusable (eye == target, up parallel to the view direction,
// fov outside (0, 180), empty image); the caller reports which.
inline bool MakeCameraFrame(const Camera& c, CameraFrame& f) {
  const Vec3 d = Sub(c.target, c.eye);
  if (Length(d) == 0 || !(c.fov_deg > 0 && c.fov_deg < 180) || c.width == 0 || c.height == 0)
    return false;
  f.forward = Normalize(d);
  const Vec3 r = Cross(f.forward, c.up);
  if (!(Length(r) > 1e-12 * Length(c.up))) return false;  // also up = 0 or NaN
  f.right = Normalize(r);
  f.up = Cross(f.right, f.forward);
  f.tan_half_y = std::tan(c.fov_deg * M_PI / 360.0);
  f.tan_half_x = f.tan_half_y * double(c.width) / double(c.height);
  return true;
}

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
#include "engine/geometry/camera_path.h"

#include <algorithm>
#include <cmath>

#include "engine/geometry/predicates.h"
#include "engine/util/check.h"

namespace xmpvo {

namespace {

constexpr double kPi = 3.14159265358979323846;

double KeyTime(const CameraPathSpec& spec, size_t k) {
  const KeyframeSpec& key = spec.keyframes[k];
  return key.time ? *key.time : double(k);
}

// The path time of frame `frame` (keyframe paths).
double FrameTime(const CameraPathSpec& spec, uint32_t frame, uint32_t n) {
  const double t0 = KeyTime(spec, 0), t1 = KeyTime(spec, spec.keyframes.size() - 1);
  if (spec.fps && !spec.frames) return std::min(t1, t0 + frame / *spec.fps);
  return n <= 1 ? t0 : t0 + (t1 - t0) * double(frame) / double(n - 1);
}

// Hermite basis of the cubic through p0 (tangent m0) at s = 0 and p1 (tangent m1) at s = 1;
// tangents per unit of s.
Vec3 Hermite(const Vec3& p0, const Vec3& m0, const Vec3& p1, const Vec3& m1, double s) {
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
               h11 = s3 - s2;
  Vec3 out;
  for (int c = 0; c < 3; ++c) out[c] = h00 * p0[c] + h10 * m0[c] + h01 * p1[c] + h11 * m1[c];
  return out;
}

// d(point)/dt at keyframe k: central difference inside, one-sided at the ends.
Vec3 Tangent(const CameraPathSpec& spec, size_t k, Vec3 KeyframeSpec::*member) {
  const size_t last = spec.keyframes.size() - 1;
  const size_t a = k == 0 ? 0 : k - 1, b = k == last ? last : k + 1;
  const double dt = KeyTime(spec, b) - KeyTime(spec, a);
  return Scale(Sub(spec.keyframes[b].*member, spec.keyframes[a].*member), 1.0 / dt);
}

Vec3 Interpolate(const CameraPathSpec& spec, size_t k, double s, double dt,
                 Vec3 KeyframeSpec::*member) {
  const Vec3& p0 = spec.keyframes[k].*member;
  const Vec3& p1 = spec.keyframes[k + 1].*member;
  if (spec.interpolation == Interpolation::kLinear) return Add(p0, Scale(Sub(p1, p0), s));
  return Hermite(p0, Scale(Tangent(spec, k, member), dt), p1,
                 Scale(Tangent(spec, k + 1, member), dt), s);
}

// The segment [k, k+1] holding time t, and the position s in [0, 1] inside it.
void Locate(const CameraPathSpec& spec, double t, size_t* k, double* s) {
  const size_t last = spec.keyframes.size() - 1;
  size_t i = 0;
  while (i + 1 < last && t >= KeyTime(spec, i + 1)) ++i;
  const double t0 = KeyTime(spec, i), t1 = KeyTime(spec, i + 1);
  *k = i;
  *s = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
}

}  // namespace

bool IsClosedPath(const CameraPathSpec& spec) {
  return spec.keyframes.empty() && spec.orbit.turns != 0 &&
         spec.orbit.turns == std::floor(spec.orbit.turns);
}

uint32_t CameraFrameCount(const CameraPathSpec& spec) {
  double n = kDefaultFrames;
  if (spec.frames) {
    n = *spec.frames;
  } else if (spec.fps) {
    double duration = 0;
    if (spec.duration)
      duration = *spec.duration;
    else if (!spec.keyframes.empty())
      duration = KeyTime(spec, spec.keyframes.size() - 1) - KeyTime(spec, 0);
    n = std::round(*spec.fps * duration) + (IsClosedPath(spec) ? 0 : 1);
  }
  return uint32_t(std::clamp(n, 1.0, double(kMaxFrames)));
}

// A path that passes within 2^-250 of a coordinate plane puts the eye on it: below that,
// the exact predicates' domain ends (predicates.h), and the shift is far below any pixel.
static void FlushTinyCoordinates(Vec3& p) {
  for (double& x : p)
    if (std::abs(x) < kMinExactCoordinate) x = 0;
}

Camera CameraAt(const CameraPathSpec& spec, uint32_t frame, double default_fov, uint32_t width,
                uint32_t height) {
  const uint32_t n = CameraFrameCount(spec);
  XMPVO_CHECK(frame < n);
  Camera cam;
  cam.width = width;
  cam.height = height;
  if (spec.keyframes.empty()) {
    const OrbitSpec& o = spec.orbit;
    XMPVO_CHECK(o.centre.has_value() && o.radius.has_value());
    const double u = IsClosedPath(spec) ? double(frame) / n
                     : n <= 1           ? 0.0
                                        : double(frame) / (n - 1);
    const Vec3 up = Normalize(o.up);
    // A unit vector normal to `up`, then the right-handed pair (x, y) of the orbit plane.
    const Vec3 a = std::abs(up[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    const Vec3 x = Normalize(Sub(a, Scale(up, Dot(a, up))));
    const Vec3 y = Cross(up, x);
    const double phi = (o.start_deg + 360.0 * o.turns * u) * kPi / 180.0;
    const double el = o.elevation_deg * kPi / 180.0;
    const Vec3 dir = Add(Scale(Add(Scale(x, std::cos(phi)), Scale(y, std::sin(phi))), std::cos(el)),
                         Scale(up, std::sin(el)));
    cam.eye = Add(*o.centre, Scale(dir, *o.radius));
    FlushTinyCoordinates(cam.eye);
    cam.target = o.target ? *o.target : *o.centre;
    cam.up = o.up;
    cam.fov_deg = o.fov_deg ? *o.fov_deg : default_fov;
    return cam;
  }
  const std::vector<KeyframeSpec>& keys = spec.keyframes;
  auto fov = [&](size_t k) { return keys[k].fov_deg ? *keys[k].fov_deg : default_fov; };
  if (keys.size() == 1) {
    cam.eye = keys[0].eye, cam.target = keys[0].target, cam.up = keys[0].up;
    cam.fov_deg = fov(0);
    return cam;
  }
  size_t k = 0;
  double s = 0;
  Locate(spec, FrameTime(spec, frame, n), &k, &s);
  const double dt = KeyTime(spec, k + 1) - KeyTime(spec, k);
  cam.eye = Interpolate(spec, k, s, dt, &KeyframeSpec::eye);
  FlushTinyCoordinates(cam.eye);
  cam.target = Interpolate(spec, k, s, dt, &KeyframeSpec::target);
  cam.up = Interpolate(spec, k, s, dt, &KeyframeSpec::up);
  cam.fov_deg = fov(k) + (fov(k + 1) - fov(k)) * s;
  return cam;
}

std::vector<Camera> SampleCameraPath(const CameraPathSpec& spec, double default_fov, uint32_t width,
                                     uint32_t height) {
  const uint32_t n = CameraFrameCount(spec);
  std::vector<Camera> out;
  out.reserve(n);
  for (uint32_t i = 0; i < n; ++i) out.push_back(CameraAt(spec, i, default_fov, width, height));
  return out;
}

std::string DescribePathPosition(const CameraPathSpec& spec, uint32_t frame) {
  if (spec.keyframes.empty()) return "on the orbit";
  if (spec.keyframes.size() == 1) return "at keyframe 0";
  size_t k = 0;
  double s = 0;
  Locate(spec, FrameTime(spec, frame, CameraFrameCount(spec)), &k, &s);
  if (s == 0) return "at keyframe " + std::to_string(k);
  if (s == 1) return "at keyframe " + std::to_string(k + 1);
  return "between keyframes " + std::to_string(k) + " and " + std::to_string(k + 1);
}

}  // namespace xmpvo

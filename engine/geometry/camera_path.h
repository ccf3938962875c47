// SPDX-License-Identifier: Apache-2.0
// Camera paths of flythrough jobs: keyframes interpolated by Catmull-Rom or linearly, or an
// orbit, sampled into one Camera per frame. Pure functions of a validated spec (jobs/flythrough/
// job_spec.h validates it); a path may go anywhere, into the mesh and through cavities.
//
// Frame count: `frames`, or fps x duration. Keyframes form an open path: frames are spread
// from the first to the last keyframe, both included (with fps, 1/fps apart from the first
// keyframe, N = round(fps x duration) + 1, the camera holding at the last keyframe past its
// time). An orbit with a whole number of turns is closed: frame N would repeat frame 0, so
// frames are i/N of the way round (N = round(fps x duration)); other orbits are open.
//
// Keyframe times: given on every keyframe (strictly increasing) or on none, when keyframe
// k is at time k. Catmull-Rom is the non-uniform (finite-difference tangent) form on those
// times, C1, passing through every keyframe; end tangents are one-sided. It interpolates
// eye, target and up; fov is always interpolated linearly (it cannot overshoot its range).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/camera.h"

namespace xmpvo {

struct KeyframeSpec {
  Vec3 eye{0, 0, 0};
  Vec3 target{0, 0, 0};
  Vec3 up{0, 0, 1};
  std::optional<double> fov_deg;  // default: the job's render.fov
  std::optional<double> time;     // seconds; all keyframes have one or none does
  bool eye_in_range = true;       // false after the job reader refused the eye (predicates.h)
};

struct OrbitSpec {
  std::optional<Vec3> centre;    // default: the centre of the mesh's bounding box
  std::optional<double> radius;  // default: 1.3 x the bounding-box diagonal
  double elevation_deg = 20;     // above the plane normal to `up`, in (-90, 90)
  double turns = 1;              // full turns over the path (negative: clockwise seen from up)
  double start_deg = 0;          // azimuth of frame 0
  std::optional<Vec3> target;    // default: the centre
  Vec3 up{0, 0, 1};
  std::optional<double> fov_deg;  // default: the job's render.fov
};

enum class Interpolation { kCatmullRom, kLinear };

struct CameraPathSpec {
  Interpolation interpolation = Interpolation::kCatmullRom;
  std::vector<KeyframeSpec> keyframes;  // empty: the orbit
  OrbitSpec orbit;                      // used when there are no keyframes
  std::optional<uint32_t> frames;       // the default is 48 unless fps is given
  std::optional<double> fps, duration;  // duration defaults to the keyframes' time span
};

inline constexpr uint32_t kDefaultFrames = 48;
inline constexpr uint32_t kMaxFrames = 1000000;

// The number of frames of a validated spec (at least 1).
uint32_t CameraFrameCount(const CameraPathSpec& spec);
// True when the path is a closed orbit (a whole, non-zero number of turns).
bool IsClosedPath(const CameraPathSpec& spec);

// The camera of frame `frame` (< CameraFrameCount). The orbit's centre and radius must be
// resolved. `default_fov` applies where the spec has none. The camera may be unusable
// (MakeCameraFrame false) where interpolation makes `up` parallel to the view direction;
// the job loader checks every frame.
Camera CameraAt(const CameraPathSpec& spec, uint32_t frame, double default_fov, uint32_t width,
                uint32_t height);
std::vector<Camera> SampleCameraPath(const CameraPathSpec& spec, double default_fov, uint32_t width,
                                     uint32_t height);

// For messages: "between keyframes 2 and 3" / "at keyframe 4" / "" for an orbit.
std::string DescribePathPosition(const CameraPathSpec& spec, uint32_t frame);

}  // namespace xmpvo

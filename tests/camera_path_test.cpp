// SPDX-License-Identifier: Apache-2.0
// Camera paths of flythrough jobs: interpolation passes through the keyframes, frame counts
// follow frames / fps x duration, orbits keep their radius and elevation.
#include "engine/geometry/camera_path.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "engine/geometry/predicates.h"

namespace xmpvo {
namespace {

constexpr double kPi = 3.14159265358979323846;

KeyframeSpec Key(Vec3 eye, Vec3 target, Vec3 up = {0, 0, 1}) {
  KeyframeSpec k;
  k.eye = eye, k.target = target, k.up = up;
  return k;
}

void ExpectNear(const Vec3& a, const Vec3& b, double tol) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], tol) << "component " << c;
}

CameraPathSpec FourKeys(Interpolation interp) {
  CameraPathSpec p;
  p.interpolation = interp;
  p.keyframes = {Key({10, 0, 0}, {0, 0, 0}), Key({0, 12, 3}, {1, 1, 0}),
                 Key({-8, 1, 6}, {0, 2, 1}, {0, 0.2, 1}), Key({2, -9, 1}, {0, 0, 0})};
  p.keyframes[1].fov_deg = 60;
  return p;
}

TEST(CameraPath, PassesThroughEveryKeyframe) {
  for (Interpolation interp : {Interpolation::kCatmullRom, Interpolation::kLinear}) {
    CameraPathSpec p = FourKeys(interp);
    p.frames = 10;  // keyframes at times 0..3 land on frames 0, 3, 6, 9
    ASSERT_EQ(CameraFrameCount(p), 10u);
    for (size_t k = 0; k < p.keyframes.size(); ++k) {
      const Camera c = CameraAt(p, uint32_t(3 * k), 45, 64, 48);
      ExpectNear(c.eye, p.keyframes[k].eye, 1e-12);
      ExpectNear(c.target, p.keyframes[k].target, 1e-12);
      ExpectNear(c.up, p.keyframes[k].up, 1e-12);
      EXPECT_NEAR(c.fov_deg, k == 1 ? 60 : 45, 1e-12);
      EXPECT_EQ(c.width, 64u);
      EXPECT_EQ(c.height, 48u);
    }
  }
}

TEST(CameraPath, LinearIsTheChordAndCatmullRomIsSmooth) {
  CameraPathSpec lin = FourKeys(Interpolation::kLinear);
  lin.frames = 7;  // frame 1 is half way from keyframe 0 to 1
  const Camera mid = CameraAt(lin, 1, 45, 64, 48);
  ExpectNear(mid.eye, {5, 6, 1.5}, 1e-12);
  EXPECT_NEAR(mid.fov_deg, 52.5, 1e-12);

  // Catmull-Rom: the velocity is continuous at inner keyframes (C1), and differs from the
  // linear path between keyframes.
  CameraPathSpec cr = FourKeys(Interpolation::kCatmullRom);
  cr.frames = 3001;  // 1000 frames per segment
  const double h = 1.0 / 1000;
  for (uint32_t key : {1000u, 2000u}) {
    const Vec3 before =
        Scale(Sub(CameraAt(cr, key, 45, 8, 8).eye, CameraAt(cr, key - 1, 45, 8, 8).eye), 1 / h);
    const Vec3 after =
        Scale(Sub(CameraAt(cr, key + 1, 45, 8, 8).eye, CameraAt(cr, key, 45, 8, 8).eye), 1 / h);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(before[c], after[c], 1.0) << key;
  }
  cr.frames = 7;
  EXPECT_GT(Length(Sub(CameraAt(cr, 1, 45, 8, 8).eye, mid.eye)), 0.1);
}

TEST(CameraPath, FrameCounts) {
  CameraPathSpec p = FourKeys(Interpolation::kCatmullRom);
  EXPECT_EQ(CameraFrameCount(p), kDefaultFrames);
  p.frames = 1;
  EXPECT_EQ(CameraFrameCount(p), 1u);
  ExpectNear(CameraAt(p, 0, 45, 8, 8).eye, p.keyframes[0].eye, 0);
  p.frames.reset();
  p.fps = 24;
  p.duration = 2;  // an open path: both ends, 1/24 s apart
  EXPECT_EQ(CameraFrameCount(p), 49u);
  p.duration.reset();  // times default to 0..3: the span is 3 s
  EXPECT_EQ(CameraFrameCount(p), 73u);

  // Keyframe times: frames 1/fps apart from the first keyframe's time.
  for (size_t k = 0; k < 4; ++k) p.keyframes[k].time = std::array<double, 4>{0, 1, 3, 4}[k];
  p.fps = 1;
  EXPECT_EQ(CameraFrameCount(p), 5u);
  ExpectNear(CameraAt(p, 1, 45, 8, 8).eye, p.keyframes[1].eye, 1e-12);
  ExpectNear(CameraAt(p, 3, 45, 8, 8).eye, p.keyframes[2].eye, 1e-12);
  ExpectNear(CameraAt(p, 4, 45, 8, 8).eye, p.keyframes[3].eye, 1e-12);
  p.duration = 6;  // past the last keyframe the camera holds there
  EXPECT_EQ(CameraFrameCount(p), 7u);
  ExpectNear(CameraAt(p, 6, 45, 8, 8).eye, p.keyframes[3].eye, 1e-12);

  CameraPathSpec orbit;
  orbit.orbit.centre = Vec3{0, 0, 0};
  orbit.orbit.radius = 1;
  orbit.fps = 10;
  orbit.duration = 2;  // closed: 20 frames, frame 20 would repeat frame 0
  EXPECT_TRUE(IsClosedPath(orbit));
  EXPECT_EQ(CameraFrameCount(orbit), 20u);
  orbit.orbit.turns = 0.5;  // open: both ends
  EXPECT_FALSE(IsClosedPath(orbit));
  EXPECT_EQ(CameraFrameCount(orbit), 21u);
}

TEST(CameraPath, OrbitKeepsRadiusElevationAndSpacing) {
  CameraPathSpec p;
  OrbitSpec& o = p.orbit;
  o.centre = Vec3{3, -2, 5};
  o.radius = 7.5;
  o.elevation_deg = 30;
  o.start_deg = 90;
  o.up = {0, 1, 1};  // a tilted orbit plane
  o.fov_deg = 30;
  p.frames = 12;
  const Vec3 up = Normalize(o.up);
  Vec3 previous{};
  for (uint32_t i = 0; i < 12; ++i) {
    const Camera c = CameraAt(p, i, 45, 32, 32);
    const Vec3 d = Sub(c.eye, *o.centre);
    EXPECT_NEAR(Length(d), 7.5, 1e-12) << i;
    EXPECT_NEAR(std::asin(Dot(d, up) / Length(d)) * 180 / kPi, 30, 1e-9) << i;
    ExpectNear(c.target, *o.centre, 0);
    EXPECT_EQ(c.fov_deg, 30);
    if (i > 0) {
      // 12 frames over one closed turn: 30 degrees apart, measured in the orbit plane.
      const Vec3 a = Sub(d, Scale(up, Dot(d, up))), b = Sub(previous, Scale(up, Dot(previous, up)));
      const double cosine = Dot(a, b) / (Length(a) * Length(b));
      EXPECT_NEAR(std::acos(std::clamp(cosine, -1.0, 1.0)) * 180 / kPi, 30, 1e-9) << i;
    }
    previous = d;
  }
  // The default up (0, 0, 1) and start 0: frame 0 lies towards +x.
  CameraPathSpec q;
  q.orbit.centre = Vec3{0, 0, 0};
  q.orbit.radius = 2;
  q.orbit.elevation_deg = 0;
  q.frames = 4;
  ExpectNear(CameraAt(q, 0, 45, 8, 8).eye, {2, 0, 0}, 1e-12);
  ExpectNear(CameraAt(q, 1, 45, 8, 8).eye, {0, 2, 0}, 1e-12);  // counter-clockwise from up
  q.orbit.turns = -1;
  ExpectNear(CameraAt(q, 1, 45, 8, 8).eye, {0, -2, 0}, 1e-12);
}

// A path within 2^-250 of a coordinate plane puts the eye on it (README, Reliability): the
// eye is input to the exact predicates, whose domain ends there (predicates.h).
TEST(CameraPath, EyesNearACoordinatePlaneAreOnIt) {
  CameraPathSpec q;
  q.orbit.centre = Vec3{0, 0, 0};
  q.orbit.radius = 0x1p-240;  // cos(90 degrees) * radius is about 3.5e-89
  q.orbit.elevation_deg = 0;
  q.frames = 4;
  for (uint32_t i = 0; i < 4; ++i) {
    const Camera c = CameraAt(q, i, 45, 8, 8);
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(InExactRange(c.eye[k])) << i << " " << k << " " << c.eye[k];
  }
  const Camera quarter = CameraAt(q, 1, 45, 8, 8);
  EXPECT_EQ(quarter.eye[0], 0.0);
  EXPECT_EQ(quarter.eye[1], 0x1p-240);
}

TEST(CameraPath, DescribesWhereAFrameIs) {
  CameraPathSpec p = FourKeys(Interpolation::kLinear);
  p.frames = 7;
  EXPECT_EQ(DescribePathPosition(p, 0), "at keyframe 0");
  EXPECT_EQ(DescribePathPosition(p, 1), "between keyframes 0 and 1");
  EXPECT_EQ(DescribePathPosition(p, 6), "at keyframe 3");
}

}  // namespace
}  // namespace xmpvo

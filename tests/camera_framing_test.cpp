// SPDX-License-Identifier: Apache-2.0
// FrameBox: the bounding sphere fits the narrower field of view exactly, presets look
// where they say, zoom divides the distance, azimuth and elevation turn the eye about the
// centre, every framed camera is usable and its eye lies in the exact predicates' domain.
#include "engine/geometry/camera_framing.h"

#include <cmath>

#include "engine/geometry/predicates.h"

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

constexpr std::array<double, 3> kLo{-1, -1, -1}, kHi{1, 1, 1};

void ExpectNear(const Vec3& a, const Vec3& b, double eps = 1e-12) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], eps) << k;
}

TEST(CameraFraming, SphereTouchesTheNarrowerFieldOfView) {
  for (uint32_t width : {100u, 400u}) {  // portrait: the horizontal fov is the narrower
    CameraFraming f;
    f.view = ViewPreset::kPlusX;
    f.fov_deg = 90;
    f.width = width, f.height = 200;
    Result<Camera> c = FrameBox(kLo, kHi, f);
    ASSERT_TRUE(c.ok()) << c.message();
    ExpectNear(c->target, {0, 0, 0});
    const double d = Length(Sub(c->eye, c->target));
    const double half_y = M_PI / 4;
    const double half_x = std::atan(std::tan(half_y) * width / 200.0);
    EXPECT_NEAR(std::asin(std::sqrt(3.0) / d), std::min(half_x, half_y), 1e-12);
    ExpectNear(Normalize(Sub(c->target, c->eye)), {1, 0, 0});  // looks along +x
    CameraFrame frame;
    EXPECT_TRUE(MakeCameraFrame(c.value(), frame));
  }
}

TEST(CameraFraming, PresetsLookAlongTheirAxis) {
  const struct {
    const char* name;
    Vec3 direction;
  } cases[] = {
      {"+x", {1, 0, 0}}, {"-x", {-1, 0, 0}}, {"+y", {0, 1, 0}}, {"-y", {0, -1, 0}},
      {"+z", {0, 0, 1}}, {"-z", {0, 0, -1}}, {"x", {1, 0, 0}},  {"iso", Normalize({-1, -1, -1})}};
  for (const auto& k : cases) {
    Result<ViewPreset> v = ParseViewPreset(k.name);
    ASSERT_TRUE(v.ok()) << k.name;
    CameraFraming f;
    f.view = v.value();
    Result<Camera> c = FrameBox({0, 0, 0}, {2, 4, 6}, f);
    ASSERT_TRUE(c.ok()) << k.name;
    ExpectNear(c->target, {1, 2, 3});
    ExpectNear(Normalize(Sub(c->target, c->eye)), k.direction);
    CameraFrame frame;
    EXPECT_TRUE(MakeCameraFrame(c.value(), frame)) << k.name;
  }
  Result<ViewPreset> bad = ParseViewPreset("sideways");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("iso"), std::string::npos);  // lists the presets
}

TEST(CameraFraming, ZoomAzimuthElevation) {
  CameraFraming f;
  f.view = ViewPreset::kPlusX;  // eye on -x, up +z
  const Camera base = FrameBox(kLo, kHi, f).value();
  const double d = Length(base.eye);
  f.zoom = 2;
  EXPECT_NEAR(Length(FrameBox(kLo, kHi, f)->eye), d / 2, 1e-12);
  f.zoom = 1;
  f.azimuth = 90;  // counter-clockwise seen from +z: -x goes to -y
  ExpectNear(FrameBox(kLo, kHi, f)->eye, {0, -d, 0}, 1e-9);
  f.azimuth = 0;
  f.elevation = 90;  // straight above, still a usable camera
  const Camera top = FrameBox(kLo, kHi, f).value();
  ExpectNear(top.eye, {0, 0, d}, 1e-9);
  CameraFrame frame;
  EXPECT_TRUE(MakeCameraFrame(top, frame));
  ExpectNear(top.up, {1, 0, 0}, 1e-12);  // the old view direction
}

TEST(CameraFraming, RefusesBadFramings) {
  CameraFraming f;
  f.zoom = 0;
  EXPECT_FALSE(FrameBox(kLo, kHi, f).ok());
  f.zoom = 1;
  f.fov_deg = 180;
  EXPECT_FALSE(FrameBox(kLo, kHi, f).ok());
  f.fov_deg = 45;
  f.elevation = NAN;
  EXPECT_FALSE(FrameBox(kLo, kHi, f).ok());
  f.elevation = 0;
  // A single point is framed as a unit sphere.
  Result<Camera> point = FrameBox({5, 5, 5}, {5, 5, 5}, f);
  ASSERT_TRUE(point.ok());
  EXPECT_GT(Length(Sub(point->eye, point->target)), 1.0);
}

// The framed eye is an input of the exact predicates like any --eye: a zoom that pushes it
// past 2^250 or onto the target is refused (once exit 1 or a silently overflowing sort),
// and a component rounding left within 2^-250 of a plane is put on it.
TEST(CameraFraming, EyeStaysInTheExactDomainOrIsRefused) {
  CameraFraming f;
  f.zoom = 1e-200;  // the eye ~1e200 away
  Result<Camera> far = FrameBox(kLo, kHi, f);
  ASSERT_FALSE(far.ok());
  EXPECT_NE(far.message().find("zoom 1e-200 puts the eye at"), std::string::npos) << far.message();
  EXPECT_NE(far.message().find("exceeds 2^250"), std::string::npos) << far.message();
  f.zoom = 1e20;  // the eye within rounding of the centre (2, 2, 2)
  Result<Camera> near = FrameBox({1, 1, 1}, {3, 3, 3}, f);
  ASSERT_FALSE(near.ok());
  EXPECT_NE(near.message().find("onto the target"), std::string::npos) << near.message();
  // A tiny mesh about the origin (inside the domain) seen from +x with a small azimuth:
  // cos and sin leave components far below 2^-250, which become 0.
  const double s = 0x1p-240;
  f.zoom = 1;
  f.view = ViewPreset::kPlusX;
  f.azimuth = 1e-30;
  Result<Camera> tiny = FrameBox({-s, -s, -s}, {s, s, s}, f);
  ASSERT_TRUE(tiny.ok()) << tiny.message();
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(InExactRange(tiny->eye[k])) << k << " " << tiny->eye[k];
  EXPECT_EQ(tiny->eye[1], 0.0);  // was about -8e-104
  EXPECT_LT(tiny->eye[0], 0.0);
}

}  // namespace
}  // namespace xmpvo

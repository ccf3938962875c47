// SPDX-License-Identifier: Apache-2.0
// CompareImages on hand-made images: RMSE, max abs error and its pixel, pixels above the
// threshold, the difference image, and the size check.
#include "render/image_diff.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

TEST(ImageDiff, IdenticalImagesDifferByNothing) {
  Image a(5, 3);
  for (size_t i = 0; i < a.rgba.size(); ++i) a.rgba[i] = float(i) * 0.01f;
  Result<ImageDiff> d = CompareImages(a, a, 0.0);
  ASSERT_TRUE(d.ok()) << d.message();
  EXPECT_EQ(d->rmse, 0.0);
  EXPECT_EQ(d->max_abs_error, 0.0);
  EXPECT_EQ(d->pixels, 15u);
  EXPECT_EQ(d->pixels_above, 0u);
  EXPECT_EQ(d->share_above(), 0.0);
}

TEST(ImageDiff, HandComputedNumbers) {
  // 2 x 2 images; b differs from a in three channels of two pixels.
  Image a(2, 2), b(2, 2);
  b.pixel(1, 0)[0] = 0.5f;   // pixel (1,0): red +0.5
  b.pixel(1, 0)[3] = -0.1f;  //              alpha -0.1
  b.pixel(0, 1)[2] = 0.05f;  // pixel (0,1): blue +0.05
  Image diff;
  Result<ImageDiff> d = CompareImages(a, b, 0.08, &diff);
  ASSERT_TRUE(d.ok()) << d.message();
  // 16 channel values; squared errors 0.25 + 0.01 + 0.0025.
  const double sq = 0.25 + double(0.1f) * double(0.1f) + double(0.05f) * double(0.05f);
  EXPECT_NEAR(d->rmse, std::sqrt(sq / 16), 1e-9);
  EXPECT_DOUBLE_EQ(d->max_abs_error, 0.5);
  EXPECT_EQ(d->max_x, 1u);
  EXPECT_EQ(d->max_y, 0u);
  EXPECT_EQ(d->pixels, 4u);
  EXPECT_EQ(d->pixels_above, 1u);  // 0.05 is under 0.08
  EXPECT_DOUBLE_EQ(d->share_above(), 0.25);
  EXPECT_EQ(d->threshold, 0.08);

  ASSERT_EQ(diff.width, 2u);
  ASSERT_EQ(diff.height, 2u);
  EXPECT_FLOAT_EQ(diff.pixel(1, 0)[0], 0.5f);
  EXPECT_FLOAT_EQ(diff.pixel(0, 1)[2], 0.05f);
  EXPECT_EQ(diff.pixel(0, 0)[0], 0.0f);
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 2; ++x) EXPECT_EQ(diff.pixel(x, y)[3], 1.0f);

  // A lower threshold catches the second pixel too; symmetric in a and b.
  Result<ImageDiff> low = CompareImages(b, a, 0.01);
  ASSERT_TRUE(low.ok());
  EXPECT_EQ(low->pixels_above, 2u);
  EXPECT_DOUBLE_EQ(low->rmse, d->rmse);
}

TEST(ImageDiff, MaxErrorPixelIsTheFirstLargest) {
  Image a(4, 3), b(4, 3);
  b.pixel(2, 1)[1] = 0.3f;
  b.pixel(3, 2)[0] = 0.3f;  // the same error later: the first one is kept
  b.pixel(0, 2)[3] = 0.2f;
  Result<ImageDiff> d = CompareImages(a, b, 0.25);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->max_x, 2u);
  EXPECT_EQ(d->max_y, 1u);
  EXPECT_EQ(d->pixels_above, 2u);
}

TEST(ImageDiff, NanCountsAsInfinitelyWrong) {
  Image a(2, 1), b(2, 1);
  b.pixel(1, 0)[2] = std::numeric_limits<float>::quiet_NaN();
  Result<ImageDiff> d = CompareImages(a, b, 1.0);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(std::isinf(d->max_abs_error));
  EXPECT_EQ(d->max_x, 1u);
  EXPECT_EQ(d->pixels_above, 1u);
}

TEST(ImageDiff, SizeMismatchIsAnError) {
  Result<ImageDiff> d = CompareImages(Image(4, 3), Image(3, 4), 0.0);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.message().find("4x3"), std::string::npos) << d.message();
  EXPECT_NE(d.message().find("3x4"), std::string::npos) << d.message();
}

}  // namespace
}  // namespace xmpvo

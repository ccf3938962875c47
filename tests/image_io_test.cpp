// SPDX-License-Identifier: Apache-2.0
// EXR and PNG writing through OpenImageIO: round trips (size, channels, values, metadata)
// and the atomic-write contract (failures name the path and leave no temporary file).
#include "render/image_io.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

namespace fs = std::filesystem;

class ImageIoTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("xmpvo_image_io_" + std::to_string(::getpid()) + "_" +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  // Every entry of the folder, to catch leftover temporary files.
  std::vector<std::string> Entries(const fs::path& folder) const {
    std::vector<std::string> out;
    for (const fs::directory_entry& e : fs::directory_iterator(folder))
      out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path dir_;
};

// Distinct values per pixel and channel, with fractions that half cannot store exactly.
Image TestImage(uint32_t w, uint32_t h) {
  Image img(w, h);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      float* p = img.pixel(x, y);
      const float a = float(x + 1) / float(w + 1);
      p[0] = a * float(y + 1) / 3.0f;  // premultiplied, up to ~h/3 (HDR)
      p[1] = a * 0.1f * float(x);
      p[2] = a / 7.0f;
      p[3] = a;
    }
  return img;
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string Lookup(const ImageMetadata& m, const std::string& key) {
  for (const auto& [k, v] : m)
    if (k == key) return v;
  return "<missing>";
}

TEST_F(ImageIoTest, ExrRoundTripHalfAndFloat) {
  const Image img = TestImage(37, 23);  // odd sizes catch stride mistakes
  const ImageMetadata meta = {{"xmpvo:method", "xmpvo"},
                              {"xmpvo:camera", R"({"eye":[1,2,3],"fov":45})"},
                              {"xmpvo:sort_ms", "12.5"},
                              {"xmpvo:audit", "violating_rays=0"}};
  for (ExrPixelType type : {ExrPixelType::kHalf, ExrPixelType::kFloat}) {
    const bool half = type == ExrPixelType::kHalf;
    SCOPED_TRACE(half ? "half" : "float");
    const std::string path = Path(half ? "half.exr" : "float.exr");
    ASSERT_TRUE(WriteExr(path, img, type, meta).ok());
    Result<ImageFile> back = ReadImage(path);
    ASSERT_TRUE(back.ok()) << back.message();
    EXPECT_EQ(back->pixel_format, half ? "half" : "float");
    ASSERT_EQ(back->image.width, img.width);
    ASSERT_EQ(back->image.height, img.height);
    double max_rel = 0;
    for (size_t i = 0; i < img.rgba.size(); ++i) {
      const double want = img.rgba[i], got = back->image.rgba[i];
      max_rel = std::max(max_rel, std::fabs(got - want) / std::max(std::fabs(want), 1e-3));
    }
    if (half) {
      EXPECT_LE(max_rel, 1.0 / 2048);  // half: 11-bit significand, rounded
      EXPECT_GT(max_rel, 0.0);         // and really stored as half
    } else {
      EXPECT_EQ(max_rel, 0.0);
    }
    for (const auto& [k, v] : meta) EXPECT_EQ(Lookup(back->metadata, k), v) << k;
  }
}

TEST_F(ImageIoTest, ExrChannelsAreNamedRgba) {
  // A file holding only the alpha plane would read back with 0 colour; R,G,B,A by name
  // is what other tools see. Read back a pure-red, half-transparent pixel.
  Image img(2, 1);
  img.pixel(0, 0)[0] = 0.5f, img.pixel(0, 0)[3] = 0.5f;
  img.pixel(1, 0)[2] = 0.25f, img.pixel(1, 0)[3] = 1.0f;
  const std::string path = Path("named.exr");
  ASSERT_TRUE(WriteExr(path, img, ExrPixelType::kHalf, {}).ok());
  Result<ImageFile> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->image.rgba, img.rgba);  // exact in half
}

TEST_F(ImageIoTest, PngIsWrittenClampedAndReadable) {
  Image img(4, 2);
  for (uint32_t x = 0; x < 4; ++x) {
    img.pixel(x, 0)[0] = img.pixel(x, 0)[1] = img.pixel(x, 0)[2] = 0.4f * float(x);  // 0..1.2
    img.pixel(x, 0)[3] = 1.0f;
  }
  img.pixel(0, 1)[0] = 0.5f, img.pixel(0, 1)[3] = 0.5f;  // premultiplied red 1, alpha .5
  const std::string path = Path("preview.png");
  ASSERT_TRUE(WritePng(path, img).ok());
  EXPECT_EQ(FileBytes(path).substr(1, 3), "PNG");
  Result<ImageFile> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->pixel_format, "uint8");
  ASSERT_EQ(back->image.width, 4u);
  ASSERT_EQ(back->image.height, 2u);
  auto srgb = [](double v) {
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  };
  for (uint32_t x = 0; x < 4; ++x) {
    const double want = srgb(std::min(0.4 * x, 1.0));  // clamped, then sRGB
    EXPECT_NEAR(back->image.pixel(x, 0)[0], want, 0.5 / 255 + 1e-6) << x;
    EXPECT_FLOAT_EQ(back->image.pixel(x, 0)[3], 1.0f);
  }
  // Straight red 1 -> sRGB 1 (255) at alpha 0.5 (128); read back premultiplied.
  EXPECT_NEAR(back->image.pixel(0, 1)[3], 128.0 / 255, 1e-6);
  EXPECT_NEAR(back->image.pixel(0, 1)[0] / back->image.pixel(0, 1)[3], 1.0, 1.0 / 255);
  EXPECT_EQ(back->image.pixel(0, 1)[1], 0.0f);
}

TEST_F(ImageIoTest, WriteIntoAMissingFolderFailsAndNamesIt) {
  const std::string folder = Path("no_such_folder");
  const std::string path = folder + "/out.exr";
  const Status s = WriteExr(path, TestImage(4, 4), ExrPixelType::kHalf, {});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(folder), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("does not exist"), std::string::npos) << s.message();
  EXPECT_FALSE(fs::exists(folder));
  EXPECT_TRUE(Entries(dir_).empty());
  const Status png = WritePng(path + ".png", TestImage(4, 4));
  EXPECT_FALSE(png.ok());
  EXPECT_TRUE(Entries(dir_).empty());
}

TEST_F(ImageIoTest, FailedWritesKeepTheExistingFileAndLeaveNoTemporary) {
  const std::string path = Path("frame.exr");
  ASSERT_TRUE(WriteExr(path, TestImage(8, 8), ExrPixelType::kFloat, {{"k", "first"}}).ok());
  const std::string before = FileBytes(path);

  Image broken = TestImage(8, 8);
  broken.rgba.pop_back();  // buffer and size disagree
  Status s = WriteExr(path, broken, ExrPixelType::kFloat, {});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  s = WriteExr(path, Image(), ExrPixelType::kFloat, {});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("empty"), std::string::npos) << s.message();
  s = WriteExr(path, TestImage(8, 8), ExrPixelType::kFloat, {{"", "no name"}});
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(FileBytes(path), before);

  // A destination that cannot be replaced by a file: the temporary file is written in
  // full, the rename fails, and it is removed again.
  const fs::path blocked = dir_ / "blocked.exr";
  fs::create_directories(blocked / "inside");
  s = WriteExr(blocked.string(), TestImage(8, 8), ExrPixelType::kHalf, {});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(blocked.string()), std::string::npos) << s.message();
  EXPECT_TRUE(fs::is_directory(blocked / "inside"));
  EXPECT_EQ(Entries(dir_), (std::vector<std::string>{"blocked.exr", "frame.exr"}));

  // A successful write replaces the old file completely.
  ASSERT_TRUE(WriteExr(path, TestImage(3, 2), ExrPixelType::kHalf, {{"k", "second"}}).ok());
  Result<ImageFile> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->image.width, 3u);
  EXPECT_EQ(Lookup(back->metadata, "k"), "second");
  EXPECT_EQ(Entries(dir_), (std::vector<std::string>{"blocked.exr", "frame.exr"}));
}

TEST_F(ImageIoTest, ExtensionDoesNotPickTheFormat) {
  // The temporary name has no .exr extension; the output must still be an EXR. So must a
  // final name with another extension.
  const std::string path = Path("frame.data");
  ASSERT_TRUE(WriteExr(path, TestImage(5, 5), ExrPixelType::kHalf, {}).ok());
  EXPECT_EQ(FileBytes(path).substr(0, 4), std::string("\x76\x2f\x31\x01", 4));  // EXR magic
}

TEST_F(ImageIoTest, ReadErrorsNameTheFile) {
  Result<ImageFile> missing = ReadImage(Path("nothing.exr"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find(Path("nothing.exr")), std::string::npos);
  EXPECT_NE(missing.message().find("no such file"), std::string::npos);

  const std::string junk = Path("junk.exr");
  std::ofstream(junk) << "this is not an image";
  Result<ImageFile> bad = ReadImage(junk);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find(junk), std::string::npos) << bad.message();

  Result<ImageFile> folder = ReadImage(dir_.string());
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.message().find("folder"), std::string::npos) << folder.message();
}

}  // namespace
}  // namespace xmpvo

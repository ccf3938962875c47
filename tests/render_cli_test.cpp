// SPDX-License-Identifier: Apache-2.0
// The `xmpvo render` and `xmpvo diff` contracts: --json keys, the EXR and its metadata,
// the comparison against the reference (cross-checked with `xmpvo diff`), exit statuses
// 2 (bad input, nothing written) and 3 (--audit found violations).
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render/image_io.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

namespace fs = std::filesystem;
using test::CmdResult;
using test::Xmpvo;

// A small frame of a small nonconvex mesh (bbox 0..10): ~1600 of 6144 pixels covered.
const std::string kScene = "builtin:cheese,cells=5000 --eye 22,-9,17 --target 5,5,5 --size 96x64 ";

class RenderCli : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("xmpvo_render_cli_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Path(const std::string& name) { return (*dir_ / name).string(); }
  static fs::path* dir_;
};
fs::path* RenderCli::dir_ = nullptr;

std::string Meta(const ImageFile& f, const std::string& key) {
  for (const auto& [k, v] : f.metadata)
    if (k == key) return v;
  return "";
}

TEST_F(RenderCli, JsonExrMetadataAndReferenceComparison) {
  const std::string out = Path("frame.exr"), png = Path("frame.png"), diff = Path("diff.exr");
  const CmdResult r = Xmpvo("render " + kScene + "--out " + out + " --png " + png +
                            " --compare-reference --diff-out " + diff + " --audit --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);  // one object, nothing else
  for (const char* key :
       {"method", "cells", "sort_ms", "render_ms", "pixels", "cell_fragments", "covered_pixels",
        "field", "out", "rmse", "max_abs_error", "pixels_above", "threshold", "reference_ms"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["method"], "xmpvo");
  EXPECT_EQ(j["field"], "scalar");  // cheese's own field
  EXPECT_EQ(j["out"], out);
  EXPECT_EQ(j["pixels"], 96 * 64);
  const uint64_t covered = j["covered_pixels"].get<uint64_t>();
  EXPECT_GT(covered, 500u);
  EXPECT_LT(covered, 96u * 64u);
  EXPECT_GT(j["cell_fragments"].get<uint64_t>(), covered);
  // An exact order: the audit finds nothing and the splats match the reference.
  ASSERT_TRUE(j.contains("audit"));
  EXPECT_EQ(j["audit"]["violating_rays"], 0);
  EXPECT_EQ(j["audit"]["rays_hit"].get<uint64_t>(), covered);
  EXPECT_TRUE(j["audit"].contains("ambiguous_rays"));
  EXPECT_EQ(j["pixels_above"], 0);
  EXPECT_LE(j["max_abs_error"].get<double>(), j["threshold"].get<double>());
  EXPECT_LE(j["rmse"].get<double>(), j["max_abs_error"].get<double>());

  Result<ImageFile> frame = ReadImage(out);
  ASSERT_TRUE(frame.ok()) << frame.message();
  EXPECT_EQ(frame->image.width, 96u);
  EXPECT_EQ(frame->image.height, 64u);
  EXPECT_EQ(frame->pixel_format, "half");
  EXPECT_EQ(Meta(frame.value(), "xmpvo:method"), "xmpvo");
  EXPECT_EQ(Meta(frame.value(), "xmpvo:field"), "scalar");
  const nlohmann::json cam = nlohmann::json::parse(Meta(frame.value(), "xmpvo:camera"));
  EXPECT_EQ(cam["eye"], nlohmann::json::parse("[22.0, -9.0, 17.0]"));
  EXPECT_EQ(cam["size"], nlohmann::json::parse("[96, 64]"));
  EXPECT_NEAR(std::stod(Meta(frame.value(), "xmpvo:sort_ms")), j["sort_ms"].get<double>(), 1e-3);
  EXPECT_NEAR(std::stod(Meta(frame.value(), "xmpvo:render_ms")), j["render_ms"].get<double>(),
              1e-3);
  EXPECT_EQ(nlohmann::json::parse(Meta(frame.value(), "xmpvo:audit"))["violating_rays"], 0);
  // Covered pixels have alpha > 0, the others the background (0,0,0,0 by default).
  uint64_t lit = 0;
  for (uint64_t p = 0; p < frame->image.num_pixels(); ++p) lit += frame->image.rgba[4 * p + 3] > 0;
  // (A very thin fragment can round to alpha 0 in half.)
  EXPECT_LE(lit, covered);
  EXPECT_GT(double(lit), 0.9 * double(covered));

  Result<ImageFile> preview = ReadImage(png);
  ASSERT_TRUE(preview.ok()) << preview.message();
  EXPECT_EQ(preview->pixel_format, "uint8");
  EXPECT_EQ(preview->image.width, 96u);

  Result<ImageFile> d = ReadImage(diff);
  ASSERT_TRUE(d.ok()) << d.message();
  EXPECT_EQ(d->pixel_format, "float");
  float max_diff = 0;
  for (uint64_t p = 0; p < d->image.num_pixels(); ++p)
    for (int c = 0; c < 3; ++c) max_diff = std::max(max_diff, d->image.rgba[4 * p + c]);
  EXPECT_LE(max_diff, j["max_abs_error"].get<double>());
}

TEST_F(RenderCli, DiffOfFloatFramesMatchesCompareReference) {
  // The same comparison two ways: render's --compare-reference, and `xmpvo diff` of a
  // float splat frame against a float --reference frame. Float EXRs are exact, so the
  // numbers agree to the last bit.
  const std::string splat = Path("splat_f.exr"), ref = Path("ref_f.exr");
  const CmdResult s = Xmpvo("render " + kScene +
                            "--method centroid --float --compare-reference --json --out " + splat);
  ASSERT_EQ(s.status, 0) << s.out;
  const CmdResult r = Xmpvo("render " + kScene + "--reference --float --json --out " + ref);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json js = nlohmann::json::parse(s.out), jr = nlohmann::json::parse(r.out);
  EXPECT_EQ(jr["method"], "reference");
  EXPECT_NEAR(jr["covered_pixels"].get<double>(), js["covered_pixels"].get<double>(),
              0.01 * js["covered_pixels"].get<double>());
  const CmdResult d = Xmpvo("diff " + splat + " " + ref + " --json --threshold 1e-4");
  ASSERT_EQ(d.status, 0) << d.out;
  const nlohmann::json jd = nlohmann::json::parse(d.out);
  EXPECT_EQ(jd["width"], 96);
  EXPECT_EQ(jd["height"], 64);
  EXPECT_DOUBLE_EQ(jd["max_abs_error"].get<double>(), js["max_abs_error"].get<double>());
  EXPECT_NEAR(jd["rmse"].get<double>(), js["rmse"].get<double>(), 1e-12);
  EXPECT_EQ(jd["max_error_pixel"], js["max_error_pixel"]);
  EXPECT_GT(jd["max_abs_error"].get<double>(), 0.0);  // centroid is wrong on this view
  EXPECT_GT(jd["pixels_above"].get<uint64_t>(), 0u);

  Result<ImageFile> f = ReadImage(splat);
  ASSERT_TRUE(f.ok()) << f.message();
  EXPECT_EQ(f->pixel_format, "float");
  EXPECT_EQ(Meta(f.value(), "xmpvo:method"), "centroid");

  // Identical files differ by nothing; the difference image is written on request.
  const std::string dimg = Path("same_diff.exr");
  const CmdResult same = Xmpvo("diff " + ref + " " + ref + " --json --out " + dimg);
  ASSERT_EQ(same.status, 0) << same.out;
  EXPECT_EQ(nlohmann::json::parse(same.out)["rmse"], 0.0);
  EXPECT_TRUE(ReadImage(dimg).ok());
}

TEST_F(RenderCli, BackgroundFillsUncoveredPixels) {
  const std::string out = Path("bg.exr");
  const CmdResult r =
      Xmpvo("render " + kScene + "--background 0.25,0.5,0.125,1 --float --json --out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  Result<ImageFile> f = ReadImage(out);
  ASSERT_TRUE(f.ok()) << f.message();
  const float* corner = f->image.pixel(0, 0);  // the mesh does not reach the corners
  EXPECT_FLOAT_EQ(corner[0], 0.25f);
  EXPECT_FLOAT_EQ(corner[1], 0.5f);
  EXPECT_FLOAT_EQ(corner[2], 0.125f);
  EXPECT_FLOAT_EQ(corner[3], 1.0f);
}

TEST_F(RenderCli, AuditOfAnApproximateOrderExitsWithThree) {
  const std::string out = Path("centroid.exr");
  const CmdResult r = Xmpvo("render " + kScene + "--method centroid --audit --json --out " + out);
  EXPECT_EQ(r.status, 3);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["audit"]["violating_rays"].get<uint64_t>(), 0u);
  EXPECT_TRUE(fs::exists(out));  // the frame is still written, flagged by the audit
}

TEST_F(RenderCli, BadInputExitsWithTwoAndWritesNothing) {
  const std::string bad_json = Path("bad_tf.json");
  std::ofstream(bad_json) << R"({"points": [[0, 1, 0, 0, 0.5], [1, 1, 0, 0]]})";
  const std::string out = Path("never.exr");
  struct Case {
    std::string args;
    std::vector<std::string> fragments;  // all in the message
  };
  const std::string with_out = kScene + "--out " + out;
  const std::vector<Case> cases = {
      {kScene, {"--out"}},
      {"builtin:cheese,cells=5000 --eye 22,-9,17 --out " + out, {"--target"}},
      {with_out + " --method xmpvo --reference", {"exclude each other"}},
      {with_out + " --field nope", {"nope", "scalar", "distance"}},  // lists the names
      {with_out + " --tf " + Path("missing.json"), {"--tf", "missing.json"}},
      {with_out + " --tf " + bad_json, {"bad_tf.json", "points[1]"}},
      {with_out + " --background 0,0,0,2", {"--background"}},
      {with_out + " --background red", {"--background"}},
      {with_out + " --background 1,0,0,0.5", {"--background", "must not exceed a", "0.5,0,0,0.5"}},
      {with_out + " --tf viridiss", {"--tf", "viridiss", "colour map: viridis, magma"}},
      {with_out + " --tf viridis --opacity ramp:2", {"--opacity ramp:2", "outside [0, 1]"}},
      {with_out + " --opacity peaks:0.5", {"--opacity peaks:0.5", "peaks:S1,S2"}},
      {kScene + "--out " + Path("never.png"), {"--out", "must end in .exr", "--png"}},
      {with_out + " --png " + Path("preview.exr"), {"--png", "must end in .png"}},
      {with_out + " --compare-reference --diff-out " + Path("d.png"), {"--diff-out", ".exr"}},
      {with_out + " --diff-out " + Path("d.exr"), {"--compare-reference"}},
      {with_out + " --compare-reference --threshold -1", {"--threshold"}},
      {kScene + "--out " + Path("no_such_folder/x.exr"), {"no_such_folder", "does not exist"}},
  };
  for (const Case& c : cases) {
    const CmdResult r = Xmpvo("render " + c.args, /*merge_stderr=*/true);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.out;
    for (const std::string& f : c.fragments)
      EXPECT_NE(r.out.find(f), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // No temporary file is left behind by the failed write.
  for (const fs::directory_entry& e : fs::directory_iterator(*dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST_F(RenderCli, ColourMapsAndOpacityPresets) {
  const std::string a = Path("viridis.exr"), b = Path("viridis_peaks.exr");
  ASSERT_EQ(Xmpvo("render " + kScene + "--float --tf viridis --out " + a).status, 0);
  const CmdResult r = Xmpvo("render " + kScene +
                            "--float --tf viridis --opacity peaks:0.3,0.7:0.05:0.95 --out " + b);
  ASSERT_EQ(r.status, 0) << r.out;
  Result<ImageFile> x = ReadImage(a), y = ReadImage(b);
  ASSERT_TRUE(x.ok() && y.ok());
  EXPECT_FALSE(x->image.rgba == y->image.rgba) << "--opacity changed nothing";
  // The same colour map from a JSON file gives the same pixels as by name.
  const std::string tf = Path("viridis_tf.json"), c = Path("viridis_file.exr");
  std::ofstream(tf) << R"({"colormap": "viridis"})";
  ASSERT_EQ(Xmpvo("render " + kScene + "--float --tf " + tf + " --out " + c).status, 0);
  Result<ImageFile> z = ReadImage(c);
  ASSERT_TRUE(z.ok());
  EXPECT_TRUE(x->image.rgba == z->image.rgba);
}

// xmpvo render and a job read a background alike (test JobSpec.BackgroundAsRender: the job).
TEST_F(RenderCli, PremultipliedBackgroundAsInAJob) {
  const std::string out = Path("half_red.exr");
  ASSERT_EQ(Xmpvo("render " + kScene + "--background 0.5,0,0,0.5 --float --out " + out).status, 0);
  Result<ImageFile> f = ReadImage(out);
  ASSERT_TRUE(f.ok());
  const float* corner = f->image.pixel(0, 0);
  EXPECT_FLOAT_EQ(corner[0], 0.5f);
  EXPECT_FLOAT_EQ(corner[1], 0.0f);
  EXPECT_FLOAT_EQ(corner[3], 0.5f);
  const CmdResult opaque =
      Xmpvo("render " + kScene + "--background 0.2,0.2,0.2 --float --out " + out);
  ASSERT_EQ(opaque.status, 0);
  EXPECT_FLOAT_EQ(ReadImage(out)->image.pixel(0, 0)[3], 1.0f);  // three numbers: opaque
}

TEST_F(RenderCli, ACycleIsAWarningOnTheTerminal) {
  const std::string out = Path("cycle.exr");
  const std::string cycle =
      "builtin:cycle --eye 0,0,10 --target 0,0,0 --up 0,1,0 --size 48x48 --out " + out;
  const CmdResult merged = Xmpvo("render " + cycle, /*merge_stderr=*/true);
  EXPECT_EQ(merged.status, 0) << merged.out;
  EXPECT_NE(merged.out.find("xmpvo: warning: 1 visibility cycle(s) (3 cells)"), std::string::npos)
      << merged.out;
  const CmdResult acyclic = Xmpvo("render " + kScene + "--out " + Path("nocycle.exr"), true);
  EXPECT_EQ(acyclic.out.find("warning"), std::string::npos) << acyclic.out;
}

TEST_F(RenderCli, DiffRejectsUnreadableFilesAndSizeMismatch) {
  const std::string a = Path("small.exr"), b = Path("wide.exr");
  Image img(4, 3), wide(5, 3);
  ASSERT_TRUE(WriteExr(a, img, ExrPixelType::kHalf, {}).ok());
  ASSERT_TRUE(WriteExr(b, wide, ExrPixelType::kHalf, {}).ok());
  const CmdResult mismatch = Xmpvo("diff " + a + " " + b, true);
  EXPECT_EQ(mismatch.status, 2);
  EXPECT_NE(mismatch.out.find("4x3"), std::string::npos) << mismatch.out;
  EXPECT_NE(mismatch.out.find("5x3"), std::string::npos) << mismatch.out;
  const CmdResult missing = Xmpvo("diff " + a + " " + Path("absent.exr"), true);
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.out.find("absent.exr"), std::string::npos) << missing.out;
  EXPECT_EQ(Xmpvo("diff " + a).status, 2);  // two images needed
  EXPECT_EQ(Xmpvo("diff " + a + " " + a + " --threshold x").status, 2);
  const CmdResult png = Xmpvo("diff " + a + " " + a + " --out " + Path("d.png"), true);
  EXPECT_EQ(png.status, 2);
  EXPECT_NE(png.out.find("must end in .exr"), std::string::npos) << png.out;
  const CmdResult text = Xmpvo("diff " + a + " " + a);
  EXPECT_EQ(text.status, 0);
  EXPECT_NE(text.out.find("rmse 0"), std::string::npos) << text.out;
}

TEST_F(RenderCli, HelpListsTheOptions) {
  const CmdResult r = Xmpvo("render --help");
  EXPECT_EQ(r.status, 0);
  for (const char* o : {"--reference", "--compare-reference", "--tf", "--png", "--float"})
    EXPECT_NE(r.out.find(o), std::string::npos) << o;
  EXPECT_EQ(Xmpvo("diff --help").status, 0);
}

}  // namespace
}  // namespace xmpvo

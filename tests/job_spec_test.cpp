// SPDX-License-Identifier: Apache-2.0
// Flythrough job files: every bad job is refused before any work with the JSON path of the
// bad value and exit status 2; defaults are filled in; the resolved job is itself a valid
// job; the schema documents every key; the example configs are valid.
#include "jobs/flythrough/job_spec.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/io/mesh_io.h"
#include "jobs/flythrough/flythrough.h"
#include "jobs/flythrough/frame_range.h"
#include "render/json_reader.h"
#include "test_folder.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct BadJob {
  const char* name;
  std::string text;
  std::string fragment;  // expected in the message
};

const std::string kMesh = R"("mesh": "builtin:cheese,cells=3000")";

std::vector<BadJob> BadJobs() {
  auto job = [](const std::string& rest) { return "{" + kMesh + ", " + rest + "}"; };
  return {
      {"no_mesh", "{}", "bad.json: mesh: missing"},
      {"syntax", "{\n  \"mesh\": \"builtin:cheese\",\n  \"camera\": {,}\n}", "bad.json:3:"},
      {"duplicate", "{" + kMesh + ", " + kMesh + "}", "key \"mesh\" appears twice"},
      {"not_object", "[1, 2]", "expected an object"},
      {"unknown_top", job(R"("cammera": {})"), "cammera: unknown key; accepted here: $schema"},
      {"unknown_nested", job(R"("render": {"sise": [4, 4]})"), "render.sise: unknown key"},
      {"keyframe_eye", job(R"("camera": {"keyframes": [{"eye": [0, 0, 9], "target": [1, 1, 1]},
           {"eye": [0, 0, 8], "target": [1, 1, 1]}, {"eye": [0, 0, 7], "target": [1, 1, 1]},
           {"eye": [1, 2], "target": [0, 0, 0]}]})"),
       "camera.keyframes[3].eye: expected 3 numbers"},
      {"keyframe_no_target", job(R"("camera": {"keyframes": [{"eye": [1, 2, 3]}]})"),
       "camera.keyframes[0].target: missing"},
      {"keyframe_target_is_eye",
       job(R"("camera": {"keyframes": [{"eye": [1, 2, 3], "target": [1, 2, 3]}]})"),
       "camera.keyframes[0].target: equals eye"},
      {"keyframe_up_parallel",
       job(R"("camera": {"keyframes": [{"eye": [0, 0, 0], "target": [0, 0, 5]}]})"),
       "camera.keyframes[0].up: parallel to the view direction"},
      {"keyframe_some_times",
       job(R"("camera": {"keyframes": [{"eye": [9, 0, 0], "target": [0, 0, 0], "time": 0},
           {"eye": [0, 9, 0], "target": [0, 0, 0]}]})"),
       "camera.keyframes[1].time: missing"},
      {"keyframe_times_decrease",
       job(R"("camera": {"keyframes": [{"eye": [9, 0, 0], "target": [0, 0, 0], "time": 2},
           {"eye": [0, 9, 0], "target": [0, 0, 0], "time": 1}]})"),
       "camera.keyframes[1].time: times must increase"},
      {"keyframes_and_orbit",
       job(R"("camera": {"keyframes": [{"eye": [9, 0, 0], "target": [0, 0, 0]}], "orbit": {}})"),
       "camera: give either keyframes or orbit"},
      {"empty_keyframes", job(R"("camera": {"keyframes": []})"), "camera.keyframes: expected"},
      {"frames_and_fps", job(R"("camera": {"frames": 10, "fps": 24, "duration": 1})"),
       "camera.frames: give either frames or fps"},
      {"fps_without_duration", job(R"("camera": {"fps": 24})"),
       "camera.fps: needs camera.duration (seconds) for an orbit"},
      {"duration_without_fps", job(R"("camera": {"duration": 3})"),
       "camera.duration: needs camera.fps"},
      {"frames_zero", job(R"("camera": {"frames": 0})"), "camera.frames: 0 is out of range"},
      {"frames_fraction", job(R"("camera": {"frames": 2.5})"),
       "camera.frames: expected an integer, got the fraction 2.5"},
      {"too_many_frames", job(R"("camera": {"fps": 1000, "duration": 100000})"),
       "more than 1000000 frames"},
      {"orbit_elevation", job(R"("camera": {"orbit": {"elevation": 90}})"),
       "camera.orbit.elevation: 90 is out of range"},
      {"orbit_radius", job(R"("camera": {"orbit": {"radius": -1}})"),
       "camera.orbit.radius: -1 is out of range"},
      {"orbit_up_zero", job(R"("camera": {"orbit": {"up": [0, 0, 0]}})"),
       "camera.orbit.up: the zero vector"},
      {"interpolation", job(R"("camera": {"interpolation": "cubic"})"),
       "camera.interpolation: \"cubic\" is not one of \"catmull-rom\", \"linear\""},
      {"method", job(R"("sort": {"method": "fast"})"), "sort.method: \"fast\" is not one of"},
      {"grid_zero", job(R"("sort": {"grid": 0})"), "sort.grid: 0 is out of range"},
      {"grid_word", job(R"("sort": {"grid": "fine"})"), "sort.grid: expected \"adaptive\""},
      {"size", job(R"("render": {"size": [640]})"), "render.size: expected [width, height]"},
      {"size_range", job(R"("render": {"size": [640, 0]})"), "render.size[1]: 0 is out of range"},
      {"size_text", job(R"("render": {"size": "640by360"})"), "render.size: \"640by360\""},
      {"fov", job(R"("render": {"fov": 200})"), "render.fov: 200 is out of range"},
      {"background", job(R"("render": {"background": [1, 1, 1, 0.5]})"),
       "render.background: premultiplied alpha"},
      {"background_type", job(R"("render": {"background": "black"})"),
       "render.background: expected [r, g, b]"},
      {"pixel_type", job(R"("render": {"pixel_type": "int"})"), "render.pixel_type"},
      {"tf_inline", job(R"("render": {"transfer_function": {"points": [[0, 1, 1, 1, 0.5]]}})"),
       "render.transfer_function"},
      {"tf_colormap", job(R"("render": {"transfer_function": {"colormap": "virdis"}})"),
       "bad.json: render.transfer_function: colormap: unknown colour map \"virdis\"; known: "
       "viridis"},
      {"tf_opacity", job(R"("render": {"transfer_function": {"colormap": "magma",
           "opacity": {"preset": "peaks", "at": [0.5], "width": 0.1}}})"),
       "bad.json: render.transfer_function: opacity.max: missing"},
      {"background_premultiplied", job(R"("render": {"background": [1, 0, 0, 0.5]})"),
       "render.background: premultiplied alpha: r, g and b must not exceed a"},
      {"tf_file", job(R"("render": {"transfer_function": "no_such_tf.json"})"),
       "render.transfer_function: no such file"},
      {"threads_type", job(R"("threads": "two")"), "threads: expected an integer, got a string"},
      {"threads_range", job(R"("threads": -1)"), "threads: -1 is out of range"},
      {"every", job(R"("audit": {"every": -2})"), "audit.every: -2 is out of range"},
      {"rays", job(R"("audit": {"rays": "some"})"), "audit.rays: expected \"pixels\""},
      {"fail_type", job(R"("audit": {"fail_on_violation": "yes"})"),
       "audit.fail_on_violation: expected true or false"},
      {"pattern_count", job(R"("output": {"pattern": "frame.exr"})"),
       "output.pattern: \"frame.exr\": needs exactly one frame number"},
      {"pattern_ext", job(R"("output": {"pattern": "f_%04d.png"})"), "must end in .exr"},
      {"pattern_dir", job(R"("output": {"pattern": "a/f_%04d.exr"})"), "a file name, not a path"},
      {"pattern_percent", job(R"("output": {"pattern": "f_%s.exr"})"), "'%' must start %d"},
      {"folder_empty", job(R"("output": {"folder": ""})"), "output.folder: empty"},
      {"orders_type", job(R"("output": {"orders": 3})"), "output.orders: expected true"},
      {"orders_ext", job(R"("output": {"orders": "o_%04d.txt"})"),
       "output.orders: \"o_%04d.txt\": must end in .npy"},
      {"orders_count", job(R"("output": {"orders": "o.npy"})"), "needs exactly one frame number"},
      {"orders_dir", job(R"("output": {"orders": "a/o_%d.npy"})"), "a file name, not a path"},
      {"renderer", job(R"("render": {"renderer": "gpu"})"), "render.renderer"},
      {"none_without_orders", job(R"("render": {"renderer": "none"})"),
       "render.renderer: \"none\" renders no image, so the job would write nothing: set "
       "output.orders"},
      {"none_with_png",
       job(R"("render": {"renderer": "none"}, "output": {"orders": true, "png": true})"),
       "output.png: needs an image"},
      {"none_with_reference", job(R"("render": {"renderer": "none"}, "output": {"orders": true},
              "audit": {"compare_reference": true})"),
       "audit.compare_reference: compares the rendered image"},
      {"mesh_missing_file", R"({"mesh": "no_such_mesh.vtk"})",
       "mesh: no such file: " /* the folder follows */},
      {"mesh_object_no_path", R"({"mesh": {"field": "x"}})", "mesh.path: missing"},
      {"mesh_type", R"({"mesh": 3})", "mesh: expected a mesh file"},
      // Found once the mesh is loaded, still before any frame.
      {"mesh_field", R"({"mesh": {"path": "builtin:cheese,cells=3000", "field": "nope"}})",
       "mesh.field:"},
      {"mesh_scene", R"({"mesh": "builtin:nosuchscene"})", "bad.json: mesh:"},
      {"mesh_cell_data_value",
       R"({"mesh": {"path": "builtin:cheese,cells=3000", "cell_data": "sometimes"}})",
       "mesh.cell_data: \"sometimes\": expected \"constant\""},
      {"mesh_cell_data_none", R"({"mesh": {"path": "builtin:cheese,cells=3000",
                                           "cell_data": "average"}})",
       "mesh.cell_data: builtin:cheese,cells=3000 has no cell data"},
      {"number_overflow", "{" + kMesh + ",\n  \"threads\": 1e400}",
       "bad.json:2:14: the number 1e400 is beyond the range of a double"},
      {"deep_nesting", "{" + kMesh + ", \"description\": " + std::string(100000, '[') +
                           std::string(100000, ']') + "}",
       "JSON nested deeper than 128 levels"},
      {"eye_huge", job(R"("camera": {"keyframes": [{"eye": [1e300, 0, 0], "target": [0, 0, 0]}]})"),
       "camera.keyframes[0].eye[0]: 1e+300 exceeds 2^250"},
      {"orbit_too_far", job(R"("camera": {"orbit": {"radius": 1e280}})"),
       "camera.orbit: frame 0 (on the orbit): eye "},
      {"interpolated_up", job(R"("camera": {"interpolation": "linear", "frames": 3, "keyframes": [
           {"eye": [10, 0, 0], "target": [0, 0, 0], "up": [0, 0, 1]},
           {"eye": [0, 10, 0], "target": [0, 0, 0], "up": [0, 0, -1]}]})"),
       "frame 1 (between keyframes 0 and 1) has up parallel"},
  };
}

// Each suite's folders under the process's test folder (test_folder.h).
std::string TempFolder(const std::string& name) { return test::Folder("job_spec/" + name); }

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// Everything `xmpvo run` checks before the first frame, in process: the job file, then the
// mesh-dependent checks (RunFlythrough with check_only).
Status CheckJob(const std::string& file) {
  Result<JobSpec> job = LoadJobFile(file);
  if (!job.ok()) return job.status();
  RunOptions options;
  options.range = AllFrames(job->num_frames());
  options.check_only = true;
  options.quiet = true;
  Result<RunOutcome> r = RunFlythrough(std::move(job).value(), options);
  return r.ok() ? Status::Ok() : r.status();
}

TEST(JobSpec, BadJobsAreRefusedWithTheJsonPathOfTheBadValue) {
  const std::string dir = TempFolder("bad");
  const std::string file = dir + "/bad.json";
  for (const BadJob& bad : BadJobs()) {
    WriteText(file, bad.text);
    const Status st = CheckJob(file);
    ASSERT_FALSE(st.ok()) << bad.name;
    EXPECT_NE(st.message().find(bad.fragment), std::string::npos)
        << bad.name << ": expected '" << bad.fragment << "' in: " << st.message();
  }
}

// A sample of the table through the command line: exit 2, the message, nothing written.
TEST(JobSpec, BadJobsExitWithStatus2AndWriteNothing) {
  const std::string dir = TempFolder("bad_cli");
  const std::set<std::string> sample = {
      "syntax",          "unknown_top",  "keyframe_eye", "mesh_missing_file", "mesh_field",
      "interpolated_up", "number_overflow", "deep_nesting", "eye_huge", "orbit_too_far"};
  size_t ran = 0;
  for (const BadJob& bad : BadJobs()) {
    if (!sample.count(bad.name)) continue;
    ++ran;
    const std::string file = dir + "/bad.json";
    WriteText(file, bad.text);
    const std::string out = dir + "/out_" + bad.name;
    const test::CmdResult r =
        test::Xmpvo("run " + file + " --out " + out + " --threads 1", /*merge_stderr=*/true);
    EXPECT_EQ(r.status, 2) << bad.name << ": " << r.out;
    EXPECT_NE(r.out.find(bad.fragment), std::string::npos)
        << bad.name << ": expected '" << bad.fragment << "' in: " << r.out;
    EXPECT_FALSE(fs::exists(out)) << bad.name << ": a refused job created its output folder";
  }
  EXPECT_EQ(ran, sample.size());
}

// A transfer function's error inside a job names the job and the path once, and a
// deeply nested one (in a file or inline) is refused, never a crash.
TEST(JobSpec, TransferFunctionErrorsNameTheirPlaceOnce) {
  Result<JobSpec> r = ParseJobText(
      R"({"mesh": "builtin:box", "render": {"transfer_function": {"points": [[0, 1, 1, 1, 2]]}}})",
      "j.json");
  ASSERT_FALSE(r.ok());
  const std::string prefix = "j.json: render.transfer_function";
  EXPECT_EQ(r.message().rfind(prefix + ": points[0][4]", 0), 0u) << r.message();
  EXPECT_EQ(r.message().find(prefix, 1), std::string::npos) << r.message();
  const std::string dir = TempFolder("tf_nested");
  WriteText(dir + "/tf.json", "{\"points\": " + std::string(100000, '[') + "}");
  WriteText(dir + "/j.json", "{" + kMesh + R"(, "render": {"transfer_function": "tf.json"}})");
  const Status st = CheckJob(dir + "/j.json");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("tf.json:1:"), std::string::npos) << st.message().substr(0, 300);
  EXPECT_NE(st.message().find("nested deeper than"), std::string::npos);
  const test::CmdResult cli =
      test::Xmpvo("run " + dir + "/j.json --check --threads 1", /*merge_stderr=*/true);
  EXPECT_EQ(cli.status, 2) << cli.out.substr(0, 300);
}

TEST(JobSpec, SeveralErrorsAreReportedTogether) {
  Result<JobSpec> r = ParseJobText(
      R"({"mesh": "builtin:box", "threads": "x", "render": {"fov": 0, "sise": 1}})", "j.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("j.json: threads:"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("j.json: render.fov:"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("j.json: render.sise: unknown key"), std::string::npos) << r.message();
}

// Each error of a job is its own line of stderr, each marked as an error.
TEST(JobSpec, EverySeveralErrorsLineCarriesThePrefix) {
  const std::string dir = TempFolder("several");
  const std::string file = dir + "/j.json";
  WriteText(file, R"({"mesh": "builtin:box", "threads": "x", "render": {"fov": 0, "sise": 1}})");
  const test::CmdResult r = test::Xmpvo("run " + file + " --check", /*merge_stderr=*/true);
  EXPECT_EQ(r.status, 2);
  size_t lines = 0, start = 0;
  while (start < r.out.size()) {
    const size_t end = r.out.find('\n', start);
    const std::string line = r.out.substr(start, end - start);
    if (!line.empty()) {
      ++lines;
      EXPECT_EQ(line.rfind("xmpvo: error: " + file + ": ", 0), 0u) << line;
    }
    start = end == std::string::npos ? r.out.size() : end + 1;
  }
  EXPECT_EQ(lines, 3u) << r.out;
}

// render.background reads as `xmpvo render --background` (RenderCli.PremultipliedBackground...).
TEST(JobSpec, BackgroundAsRender) {
  Result<JobSpec> half =
      ParseJobText("{" + kMesh + R"(, "render": {"background": [0.5, 0, 0, 0.5]}})", "j.json");
  ASSERT_TRUE(half.ok()) << half.message();
  EXPECT_EQ(half->render.background, (std::array<float, 4>{0.5f, 0, 0, 0.5f}));
  Result<JobSpec> opaque =
      ParseJobText("{" + kMesh + R"(, "render": {"background": [0.2, 0.2, 0.2]}})", "j.json");
  ASSERT_TRUE(opaque.ok());
  EXPECT_EQ(opaque->render.background[3], 1.0f);
  Result<JobSpec> none = ParseJobText("{" + kMesh + "}", "j.json");
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->render.background, (std::array<float, 4>{0, 0, 0, 0}));
}

TEST(JobSpec, ColourMapsByNameOrObject) {
  Result<JobSpec> named =
      ParseJobText("{" + kMesh + R"(, "render": {"transfer_function": "magma"}})", "j.json");
  ASSERT_TRUE(named.ok()) << named.message();
  Result<JobSpec> object = ParseJobText(
      "{" + kMesh + R"(, "render": {"transfer_function": {"colormap": "magma"}}})", "j.json");
  ASSERT_TRUE(object.ok()) << object.message();
  ASSERT_EQ(named->render.transfer.points.size(), object->render.transfer.points.size());
  EXPECT_GT(named->render.transfer.points.size(), 5u);
  EXPECT_FLOAT_EQ(named->render.transfer.points[0].rgba[2], 0.013866f);  // magma's first entry
  Result<JobSpec> peaks = ParseJobText("{" + kMesh + R"(, "render": {"transfer_function":
      {"colormap": "turbo", "opacity": {"preset": "peaks", "at": [0.25, 0.75], "width": 0.05,
       "max": 0.9}}}})",
                                       "j.json");
  ASSERT_TRUE(peaks.ok()) << peaks.message();
  double top = 0;
  for (const TfPoint& p : peaks->render.transfer.points)
    if (std::abs(p.s - 0.75) < 1e-12) top = p.rgba[3];
  EXPECT_FLOAT_EQ(float(top), 0.9f);
}

// Walks the schema's properties and compares every "default" with what the code fills in.
void CheckSchemaDefaults(const json& resolved, const json& schema, const json& root,
                         const std::string& path, size_t* compared) {
  const json* s = &schema;
  if (s->contains("$ref")) {
    const std::string ref = (*s)["$ref"];
    s = &root["$defs"][ref.substr(ref.rfind('/') + 1)];
  }
  if (s->contains("default") && !resolved.is_object()) {
    const json& d = (*s)["default"];
    // nlohmann compares numbers by value (the resolved job writes 45.0 where the schema has 45).
    EXPECT_TRUE(d == resolved) << path << ": the schema says " << d.dump() << ", the code "
                               << resolved.dump();
    ++*compared;
  }
  if (resolved.is_object() && s->contains("properties"))
    for (auto it = resolved.begin(); it != resolved.end(); ++it)
      if ((*s)["properties"].contains(it.key()))
        CheckSchemaDefaults(it.value(), (*s)["properties"][it.key()], root, path + "." + it.key(),
                            compared);
}

TEST(JobSpec, TheSchemaDefaultsAreTheCodeDefaults) {
  std::ifstream schema_file(std::string(XMPVO_SOURCE_DIR) + "/configs/job.schema.json");
  const json schema = json::parse(schema_file);
  Result<JobSpec> job =
      ParseJobText("{" + kMesh + R"(, "camera": {"orbit": {}}})", "/tmp/x/d.json");
  ASSERT_TRUE(job.ok()) << job.message();
  const json resolved = json::parse(ResolvedJobJson(job.value()).dump());
  size_t compared = 0;
  CheckSchemaDefaults(resolved, schema, schema, "", &compared);
  EXPECT_GT(compared, 15u);
}

TEST(JobSpec, OtherCommandLineMistakesExit2) {
  const std::string dir = TempFolder("cli");
  const std::string file = dir + "/j.json";
  WriteText(file, "{" + kMesh + R"(, "camera": {"frames": 6}})");
  for (const char* frames : {"0:7", "a:b"}) {  // the rest: FramePatternsAndRanges
    const test::CmdResult r =
        test::Xmpvo("run " + file + " --out " + dir + "/o --frames " + std::string(frames), true);
    EXPECT_EQ(r.status, 2) << frames << ": " << r.out;
    EXPECT_NE(r.out.find("--frames"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("the job has 6 frames"), std::string::npos) << r.out;
  }
  EXPECT_EQ(test::Xmpvo("run " + dir + "/missing.json", true).status, 2);
  EXPECT_EQ(test::Xmpvo("run " + file + " --out /proc/xmpvo_cannot", true).status, 2);
}

TEST(JobSpec, DefaultsAreFilledAndTheResolvedJobIsAValidJob) {
  const std::string dir = TempFolder("defaults");
  Result<JobSpec> job = ParseJobText("{" + kMesh + "}", dir + "/minimal.json");
  ASSERT_TRUE(job.ok()) << job.message();
  EXPECT_EQ(job->num_frames(), 48u);
  EXPECT_EQ(job->render.width, 640u);
  EXPECT_EQ(job->render.height, 360u);
  EXPECT_EQ(job->sort.method, SortMethod::kXmpvo);
  EXPECT_EQ(job->audit.every, 1u);
  EXPECT_TRUE(job->audit.fail_on_violation);
  EXPECT_EQ(job->output.pattern, "frame_%04d.exr");
  EXPECT_EQ(job->FrameFileName(7), "frame_0007.exr");
  EXPECT_EQ(fs::path(job->output.resolved).filename(), "minimal");  // out/<job name>

  Result<TetMesh> mesh = LoadMesh(job->mesh.resolved);
  ASSERT_TRUE(mesh.ok());
  Result<RenderInputs> in = ResolveAgainstMesh(mesh.value(), &job.value());
  ASSERT_TRUE(in.ok()) << in.message();
  const nlohmann::ordered_json resolved = ResolvedJobJson(job.value());
  EXPECT_TRUE(resolved["camera"]["orbit"].contains("centre"));
  EXPECT_TRUE(resolved["camera"]["orbit"].contains("radius"));
  EXPECT_EQ(resolved["mesh"]["field"], in->scalar.name);
  EXPECT_TRUE(resolved["render"]["transfer_function"].contains("range"));
  EXPECT_TRUE(resolved["render"]["transfer_function"].contains("unit_length"));
  const std::string hash = JobHash(job.value(), mesh.value(), in->scalar.values);

  // Read back as a job (from another folder: input paths are absolute), it is the same job.
  Result<JobSpec> again = ParseJobText(resolved.dump(), "/tmp/elsewhere/again.json");
  ASSERT_TRUE(again.ok()) << again.message();
  Result<RenderInputs> in2 = ResolveAgainstMesh(mesh.value(), &again.value());
  ASSERT_TRUE(in2.ok());
  EXPECT_EQ(ResolvedJobJson(again.value()).dump(), resolved.dump());
  EXPECT_EQ(JobHash(again.value(), mesh.value(), in2->scalar.values), hash);

  // What decides pixels changes the hash; where the frames go does not.
  JobSpec other = again.value();
  SetOutputFolder(&other, "/tmp/another/folder");
  other.threads = 7;
  EXPECT_EQ(JobHash(other, mesh.value(), in2->scalar.values), hash);
  other.render.fov_deg = 30;
  EXPECT_NE(JobHash(other, mesh.value(), in2->scalar.values), hash);
  other = again.value();
  other.sort.method = SortMethod::kCentroid;
  EXPECT_NE(JobHash(other, mesh.value(), in2->scalar.values), hash);
  TetMesh moved = mesh.value();
  moved.positions[0] += 1e-9;
  EXPECT_NE(JobHash(again.value(), moved, in2->scalar.values), hash);
}

TEST(JobSpec, RelativeInputPathsStartAtTheJobFile) {
  const std::string dir = TempFolder("relative");
  fs::create_directories(dir + "/sub/data");
  WriteText(dir + "/sub/data/tf.json", R"({"points": [[0, 1, 0, 0, 0.1], [1, 0, 0, 1, 0.5]]})");
  fs::copy_file(test::SharedMesh("spx.inp"), dir + "/sub/data/spx.inp");
  const std::string file = dir + "/sub/job.json";
  WriteText(file, R"({"mesh": "data/spx.inp", "render": {"transfer_function": "data/tf.json"}})");
  Result<JobSpec> job = LoadJobFile(file);
  ASSERT_TRUE(job.ok()) << job.message();
  EXPECT_EQ(fs::path(job->mesh.resolved), fs::path(dir) / "sub/data/spx.inp");
  EXPECT_EQ(job->render.transfer.points.size(), 2u);
  EXPECT_FLOAT_EQ(job->render.transfer.points[1].rgba[3], 0.5f);
}

// Walks the resolved job and checks every key path against the schema's properties.
void CheckAgainstSchema(const json& value, const json& schema, const json& root,
                        const std::string& path) {
  const json* s = &schema;
  if (s->contains("$ref")) {
    const std::string ref = (*s)["$ref"];  // "#/$defs/NAME"
    s = &root["$defs"][ref.substr(ref.rfind('/') + 1)];
  }
  if (!value.is_object() && !value.is_array()) return;
  // Where the schema offers alternatives, the object or array form is the one to walk.
  if (s->contains("oneOf"))
    for (const json& alt : (*s)["oneOf"]) {
      const json* a = &alt;
      if (a->contains("$ref")) {
        const std::string ref = (*a)["$ref"];
        a = &root["$defs"][ref.substr(ref.rfind('/') + 1)];
      }
      if ((value.is_object() && a->value("type", "") == "object") ||
          (value.is_array() && a->value("type", "") == "array"))
        s = a;
    }
  if (value.is_object()) {
    ASSERT_TRUE(s->contains("properties")) << path << " is an object the schema does not describe";
    for (auto it = value.begin(); it != value.end(); ++it) {
      const std::string key = path.empty() ? it.key() : path + "." + it.key();
      ASSERT_TRUE((*s)["properties"].contains(it.key())) << key << " is not in the schema";
      const json& sub = (*s)["properties"][it.key()];
      EXPECT_TRUE(sub.contains("description") || sub.contains("$ref") || sub.contains("type") ||
                  sub.contains("enum") || sub.contains("oneOf"))
          << key;
      CheckAgainstSchema(it.value(), sub, root, key);
    }
  } else if (s->contains("items")) {
    for (size_t i = 0; i < value.size(); ++i)
      CheckAgainstSchema(value[i], (*s)["items"], root, path + "[" + std::to_string(i) + "]");
  }
}

TEST(JobSpec, TheSchemaDocumentsEveryKeyAndTheConfigsAreValid) {
  const std::string configs = std::string(XMPVO_SOURCE_DIR) + "/configs";
  std::ifstream schema_file(configs + "/job.schema.json");
  ASSERT_TRUE(schema_file.good());
  const json schema = json::parse(schema_file);
  EXPECT_EQ(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");

  // Both camera forms, every key filled in.
  for (const char* camera : {R"("camera": {"orbit": {}})",
                             R"("camera": {"keyframes": [{"eye": [40, 1, 2], "target": [4, 4, 4]},
                                    {"eye": [30, 9, 2], "target": [4, 4, 4]}], "fps": 4})"}) {
    Result<JobSpec> job = ParseJobText("{" + kMesh + ", " + camera + "}", "/tmp/x/schema.json");
    ASSERT_TRUE(job.ok()) << job.message();
    Result<TetMesh> mesh = LoadMesh(job->mesh.resolved);
    ASSERT_TRUE(mesh.ok());
    ASSERT_TRUE(ResolveAgainstMesh(mesh.value(), &job.value()).ok());
    const json resolved = json::parse(ResolvedJobJson(job.value()).dump());
    CheckAgainstSchema(resolved, schema, schema, "");
  }

  // The flythrough examples (configs/ also holds benchmark configs of other commands).
  for (const char* name : {"default.json", "spx.json", "t5_voids.json", "stress_1m.json"}) {
    Result<JobSpec> job = LoadJobFile(configs + "/" + name);
    EXPECT_TRUE(job.ok()) << name << ": " << job.message();
  }
}

TEST(JobSpec, OrdersKeysAndTheOrdersOnlyRenderer) {
  Result<JobSpec> plain = ParseJobText("{" + kMesh + "}", "/tmp/x/o.json");
  ASSERT_TRUE(plain.ok()) << plain.message();
  EXPECT_FALSE(plain->writes_orders());
  EXPECT_TRUE(plain->writes_images());
  EXPECT_EQ(ResolvedJobJson(plain.value())["output"]["orders"], false);

  Result<JobSpec> on =
      ParseJobText("{" + kMesh + R"(, "output": {"orders": true}})", "/tmp/x/o.json");
  ASSERT_TRUE(on.ok()) << on.message();
  EXPECT_EQ(on->output.orders, kDefaultOrders);
  EXPECT_EQ(on->OrderFileName(7), "order_0007.npy");

  Result<JobSpec> only = ParseJobText(
      "{" + kMesh + R"(, "render": {"renderer": "none"}, "output": {"orders": "v%d.npy"}})",
      "/tmp/x/o.json");
  ASSERT_TRUE(only.ok()) << only.message();
  EXPECT_FALSE(only->writes_images());
  EXPECT_EQ(only->OrderFileName(12), "v12.npy");
  // The resolved job says so and reads back as the same job.
  const nlohmann::ordered_json resolved = ResolvedJobJson(only.value());
  EXPECT_EQ(resolved["render"]["renderer"], "none");
  EXPECT_EQ(resolved["output"]["orders"], "v%d.npy");
  Result<JobSpec> again = ParseJobText(resolved.dump(), "/tmp/x/o.json");
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(again->output.orders, "v%d.npy");
  EXPECT_EQ(again->render.renderer, RendererKind::kNone);
}

TEST(JobSpec, FramePatternsAndRanges) {
  std::string why;
  EXPECT_TRUE(ValidFramePattern("frame_%04d.exr", &why));
  EXPECT_TRUE(ValidFramePattern("%d.exr", &why));
  EXPECT_TRUE(ValidFramePattern("100%%_%06d.exr", &why));
  EXPECT_FALSE(ValidFramePattern("%d_%d.exr", &why));
  EXPECT_FALSE(ValidFramePattern("%04x.exr", &why));
  EXPECT_EQ(FormatFramePattern("frame_%04d.exr", 12), "frame_0012.exr");
  EXPECT_EQ(FormatFramePattern("100%%_%d.exr", 12345), "100%_12345.exr");
  EXPECT_EQ(FormatFramePattern("f%3d.exr", 5), "f  5.exr");

  Result<FrameRange> r = ParseFrameRange("2:10:3", 48);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->Indices(), (std::vector<uint32_t>{2, 5, 8}));
  EXPECT_EQ(ParseFrameRange(":3", 48)->Indices(), (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(ParseFrameRange("45:", 48)->Indices(), (std::vector<uint32_t>{45, 46, 47}));
  EXPECT_EQ(ParseFrameRange("7", 48)->Indices(), (std::vector<uint32_t>{7}));
  EXPECT_TRUE(ParseFrameRange("0:48", 48)->Covers(48));
  EXPECT_FALSE(ParseFrameRange("0:48:2", 48)->Covers(48));
  EXPECT_FALSE(ParseFrameRange("48", 48).ok());
  EXPECT_FALSE(ParseFrameRange("0:49", 48).ok());
  EXPECT_FALSE(ParseFrameRange("-1:4", 48).ok());
}

TEST(JobSpec, JsonSyntaxErrorsGiveLineAndColumn) {
  Result<json> j = ParseJsonText("{\n  \"a\": 1,\n  \"b\": [1, 2,, 3]\n}", "f.json");
  ASSERT_FALSE(j.ok());
  EXPECT_NE(j.message().find("f.json:3:"), std::string::npos) << j.message();
}

}  // namespace
}  // namespace xmpvo

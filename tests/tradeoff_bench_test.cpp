// SPDX-License-Identifier: Apache-2.0
// The trade-off bench (`xmpvo bench JOB.json`): the job file is validated like every xmpvo
// input, and on small meshes the measurements tell exact methods from approximate ones.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "jobs/bench/svg_chart.h"
#include "jobs/bench/tradeoff_benchmark.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

namespace fs = std::filesystem;

// A fresh folder under the system's temporary folder, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/xmpvo_tradeoff_test_XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string Write(const std::string& name, const std::string& text) const {
    const std::string p = path_ + "/" + name;
    std::ofstream(p) << text;
    return p;
  }

 private:
  std::string path_;
};

std::string ErrorOf(const std::string& text) {
  Result<TradeoffJob> job = ParseTradeoffJob(text, "job.json");
  EXPECT_FALSE(job.ok()) << text;
  return job.ok() ? "" : job.message();
}

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(TradeoffJobTest, DefaultsAndPaths) {
  TempDir dir;
  fs::create_directories(dir.path() + "/configs");
  dir.Write("mesh.vtk", "not read at parse time");
  Result<TradeoffJob> job = ParseTradeoffJob(
      R"({"meshes": ["builtin:box,cells=2000", "../mesh.vtk"]})", dir.path() + "/configs/a.json");
  ASSERT_TRUE(job.ok()) << job.message();
  EXPECT_EQ(job->meshes_resolved[0], "builtin:box,cells=2000");
  EXPECT_EQ(job->meshes_resolved[1], dir.path() + "/mesh.vtk");
  EXPECT_EQ(job->methods.size(), DefaultBenchMethods().size());
  EXPECT_EQ(job->views.count, 8u);
  EXPECT_EQ(job->views.width, 160u);
  EXPECT_EQ(job->repeats, 3u);
  EXPECT_EQ(job->output_folder, "out/a");
  EXPECT_FALSE(job->stability.has_value());
  ASSERT_EQ(job->transfer_functions.size(), 3u);
  EXPECT_EQ(job->transfer_functions[0].name, "translucent");

  Result<TradeoffJob> tfs = ParseTradeoffJob(
      R"({"meshes": ["builtin:box"], "transfer_functions": [{"name": "v", "transfer_function":
          "viridis"}, {"name": "p", "transfer_function": {"colormap": "magma", "opacity":
          "constant:0.5"}}]})",
      "job.json");
  ASSERT_TRUE(tfs.ok()) << tfs.message();
  ASSERT_EQ(tfs->transfer_functions.size(), 2u);
  EXPECT_EQ(tfs->transfer_functions[1].name, "p");
  EXPECT_FLOAT_EQ(tfs->transfer_functions[1].spec.points[0].rgba[3], 0.5f);
}

TEST(TradeoffJobTest, EveryMistakeNamesItsJsonPath) {
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "view": {}})"),
                  "job.json: view: unknown key; accepted here:"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "views": {"cont": 3}})"),
                  "job.json: views.cont: unknown key"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "repeats": "3"})"),
                  "job.json: repeats: expected an integer, got a string"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "views": {"width": 0}})"),
                  "views.width: 0 is out of range"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "views": {"fov": 180}})"),
                  "views.fov: 180 is out of range"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "methods": ["centroid", "xmpvo-q"]})"),
                  "methods[1]: unknown method 'xmpvo-q'"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "methods": ["xmpvo", "xmpvo-g20"]})"),
                  "methods[1]: method listed twice"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": [3]})"), "meshes[0]: expected a string, got a number"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["no/such/mesh.vtk"]})"),
                  "meshes[0]: mesh file no/such/mesh.vtk does not exist"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": []})"), "meshes: expected a non-empty array"));
  EXPECT_TRUE(Has(ErrorOf(R"({"description": "x"})"), "nothing to run"));
  EXPECT_TRUE(Has(ErrorOf(R"({"stability": {"cases": ["cycle", "nope"]}})"),
                  "stability.cases[1]: unknown case \"nope\""));
  EXPECT_TRUE(Has(ErrorOf(R"({"stability": {"methods": ["vtk"]}})"), "not stability"));
  EXPECT_TRUE(
      Has(ErrorOf(R"({"stability": {"width": 8, "colour": 1}})"), "stability.colour: unknown key"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "output": {"folder": 3}})"),
                  "output.folder: expected a string"));
  EXPECT_TRUE(Has(ErrorOf("{\"meshes\": [\"builtin:box\"],\n \"repeats\": }"), "job.json:2:"));
  EXPECT_TRUE(Has(ErrorOf(R"([1, 2])"), "expected an object"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "transfer_functions": [{"name": "a b",
                  "transfer_function": "viridis"}]})"),
                  "transfer_functions[0].name: expected letters"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "transfer_functions": [{"name": "a",
                  "transfer_function": {"colormap": "nope"}}]})"),
                  "transfer_functions[0].transfer_function: colormap: unknown colour map"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "transfer_functions": [{"name": "a",
                  "transfer_function": "gray"}, {"name": "a", "transfer_function": "gray"}]})"),
                  "\"a\" is listed twice"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "transfer_functions": [{"name": "a"}]})"),
                  "transfer_functions[0].transfer_function: missing"));
  // Several mistakes come back together.
  const std::string two = ErrorOf(R"({"meshes": ["builtin:box"], "repeats": 0, "threads": -1})");
  EXPECT_TRUE(Has(two, "repeats:") && Has(two, "threads:")) << two;
}

TEST(TradeoffJobTest, TruthAndReferenceLimit) {
  Result<TradeoffJob> plain = ParseTradeoffJob(R"({"meshes": ["builtin:box"]})", "job.json");
  ASSERT_TRUE(plain.ok()) << plain.message();
  EXPECT_EQ(plain->truth, TradeoffTruth::kReference);
  EXPECT_EQ(TruthFor(plain.value(), 4000000000u), TradeoffTruth::kReference);

  Result<TradeoffJob> job = ParseTradeoffJob(
      R"({"meshes": ["builtin:box"], "truth": "reference", "reference_limit": 300000})",
      "job.json");
  ASSERT_TRUE(job.ok()) << job.message();
  EXPECT_EQ(job->reference_limit, 300000u);
  EXPECT_EQ(TruthFor(job.value(), 300000), TradeoffTruth::kReference);
  EXPECT_EQ(TruthFor(job.value(), 300001), TradeoffTruth::kXmpvo);
  Result<TradeoffJob> splat =
      ParseTradeoffJob(R"({"meshes": ["builtin:box"], "truth": "xmpvo"})", "job.json");
  ASSERT_TRUE(splat.ok()) << splat.message();
  EXPECT_EQ(TruthFor(splat.value(), 10), TradeoffTruth::kXmpvo);
  // The outputs say what the truth is and bound it.
  EXPECT_TRUE(Has(TruthDescription(TradeoffTruth::kXmpvo), "within 3e-05 per channel"));
  EXPECT_TRUE(Has(TruthDescription(TradeoffTruth::kReference), "reference ray caster"));

  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "truth": "splat"})"),
                  "job.json: truth: unknown truth \"splat\": \"reference\""));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "truth": 1})"),
                  "job.json: truth: expected a string"));
  EXPECT_TRUE(Has(ErrorOf(R"({"meshes": ["builtin:box"], "reference_limit": -1})"),
                  "job.json: reference_limit: -1 is out of range"));
}

TEST(TradeoffJobTest, MethodNames) {
  EXPECT_EQ(ParseBenchMethod("xmpvo").value().label, "xmpvo-g20");
  EXPECT_EQ(ParseBenchMethod("xmpvo-g64").value().params.grid, 64u);
  EXPECT_TRUE(ParseBenchMethod("xmpvo-adaptive").value().params.adaptive);
  EXPECT_EQ(ParseBenchMethod("brute").value().params.method, SortMethod::kBrute);
  EXPECT_TRUE(ParseBenchMethod("vtk").value().vtk);
  for (const char* bad : {"xmpvo-g0", "xmpvo-g5000", "xmpvo-g", "xmpvo-gx", "centroids", ""})
    EXPECT_FALSE(ParseBenchMethod(bad).ok()) << bad;
}

// A small job on two meshes: exact methods see no violating rays and match the reference
// image to float rounding; centroid on the cheese does neither.
TEST(TradeoffBenchTest, SmallJobTellsExactFromApproximate) {
  TradeoffJob job;
  job.meshes = job.meshes_resolved = {"builtin:cheese,cells=8000", "builtin:box,cells=2000"};
  job.methods = {ParseBenchMethod("centroid").value(), ParseBenchMethod("xmpvo").value(),
                 ParseBenchMethod("xmpvo-adaptive").value(), ParseBenchMethod("brute").value()};
  job.views.count = 3;
  job.views.width = 64;
  job.views.height = 48;
  job.repeats = 2;
  Result<TradeoffResult> r = RunTradeoffBench(job, true);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->rows.size(), 2u * 4u * 3u);
  double centroid_cheese_rmse = 0, exact_rmse = 0;
  uint64_t centroid_cheese_bad = 0;
  for (const TradeoffRow& row : r->rows) {
    EXPECT_EQ(row.samples.size(), 2u);
    EXPECT_GT(row.rays_hit, 200u) << row.mesh << " " << row.method << " view " << row.view;
    EXPECT_EQ(row.rays, 64u * 48u);
    EXPECT_GE(row.rmse, 0);
    EXPECT_LE(row.sort_ms_min, row.sort_ms);
    EXPECT_LE(row.sort_ms, row.sort_ms_max);
    if (row.method != "centroid") {
      EXPECT_EQ(row.violating_rays, 0u) << row.mesh << " " << row.method << " view " << row.view;
      exact_rmse = std::max(exact_rmse, row.rmse);
    } else if (row.mesh == "builtin:cheese,cells=8000") {
      centroid_cheese_bad += row.violating_rays;
      centroid_cheese_rmse = std::max(centroid_cheese_rmse, row.rmse);
    }
  }
  EXPECT_GT(centroid_cheese_bad, 0u);
  // Per transfer function: exact orders stay within 1/255 of the reference on every pixel;
  // with the opaque one, centroid's mistakes show on the cheese.
  ASSERT_EQ(r->tf_names, (std::vector<std::string>{"translucent", "iso", "opaque"}));
  double centroid_opaque = 0;
  for (const TradeoffRow& row : r->rows) {
    ASSERT_EQ(row.tf_rmse.size(), 3u);
    ASSERT_EQ(row.tf_share_above.size(), 3u);
    EXPECT_EQ(row.tf_rmse[0], row.rmse);
    EXPECT_GT(row.render_ms, 0);
    if (row.method != "centroid")
      for (double share : row.tf_share_above) EXPECT_EQ(share, 0) << row.mesh << " " << row.method;
    else if (row.mesh == "builtin:cheese,cells=8000")
      centroid_opaque = std::max(centroid_opaque, row.tf_share_above[2]);
  }
  EXPECT_GT(centroid_opaque, 0);
  EXPECT_LT(exact_rmse, 1e-5);
  EXPECT_GT(centroid_cheese_rmse, 10 * exact_rmse);

  ASSERT_EQ(r->summary.size(), 8u);
  for (const TradeoffSummary& s : r->summary) {
    EXPECT_EQ(s.views, 3u);
    EXPECT_GT(s.ratio_to_centroid, 0) << s.mesh << " " << s.method;
    if (s.method == "centroid") {
      EXPECT_DOUBLE_EQ(s.ratio_to_centroid, 1);
    }
    EXPECT_LE(s.sort_ms_min, s.sort_ms);
    EXPECT_LE(s.sort_ms, s.sort_ms_max);
  }

  TempDir dir;
  ASSERT_TRUE(WriteTradeoffOutputs(r.value(), dir.path() + "/out").ok());
  for (const char* f :
       {"tradeoff_rows.csv", "tradeoff_summary.csv", "tradeoff_time_vs_violations.svg",
        "tradeoff_time_vs_rmse.svg", "tradeoff_table.md", "tradeoff_accuracy_translucent.svg",
        "tradeoff_accuracy_iso.svg", "tradeoff_accuracy_opaque.svg"})
    EXPECT_TRUE(fs::exists(dir.path() + "/out/" + f)) << f;
  const std::string summary = TradeoffSummaryCsv(r->summary, r->tf_names);
  EXPECT_TRUE(Has(summary, ",frame_ms,truth,rmse_mean_translucent,share_above_mean_translucent,"));
  const std::string table = TradeoffReadmeTable(r.value());
  EXPECT_TRUE(Has(table, "| `cheese,cells=8000` | ")) << table;
  EXPECT_TRUE(Has(table, "pixels > 1/255, opaque: centroid / xmpvo-g20")) << table;
  const std::string rows = TradeoffRowsCsv(r->rows, r->tf_names);
  EXPECT_EQ(size_t(std::count(rows.begin(), rows.end(), '\n')), 1 + r->rows.size());
  const std::string svg = TradeoffChart(r.value(), false);
  EXPECT_TRUE(Has(svg, "<svg") && Has(svg, "</svg>"));
  for (const char* m : {"centroid", "xmpvo-g20", "xmpvo-adaptive", "brute"})
    EXPECT_TRUE(Has(svg, std::string(">") + m + "</text>")) << m;
  EXPECT_TRUE(Has(svg, "cheese,cells=8000 (")) << "one panel per mesh";
  EXPECT_TRUE(Has(TradeoffTable(r.value()), "| `builtin:box,cells=2000` |"));
}

// The "xmpvo" truth: the exact order's own splat is the image compared with, so xmpvo-g20
// is 0 off on every pixel, centroid still shows its mistakes, and the outputs say which
// truth each row had. reference_limit switches a mesh above it to that truth.
TEST(TradeoffBenchTest, XmpvoTruthAboveTheReferenceLimit) {
  TradeoffJob job;
  job.meshes = job.meshes_resolved = {"builtin:box,cells=2000", "builtin:cheese,cells=8000"};
  job.methods = {ParseBenchMethod("centroid").value(), ParseBenchMethod("xmpvo").value()};
  job.views.count = 2;
  job.views.width = 64;
  job.views.height = 48;
  job.repeats = 1;
  job.reference_limit = 5000;  // the box has 2,000 cells, the cheese ~8,000
  Result<TradeoffResult> r = RunTradeoffBench(job, true);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->rows.size(), 2u * 2u * 2u);
  double centroid_cheese = 0, exact_box_rmse = 0;
  for (const TradeoffRow& row : r->rows) {
    const bool cheese = row.mesh == "builtin:cheese,cells=8000";
    EXPECT_EQ(row.truth, cheese ? "xmpvo" : "reference") << row.mesh;
    if (row.method == "xmpvo-g20") {
      for (double share : row.tf_share_above) EXPECT_EQ(share, 0) << row.mesh;
      if (cheese)
        for (double rmse : row.tf_rmse) EXPECT_EQ(rmse, 0) << "its own image";
      else
        exact_box_rmse = std::max(exact_box_rmse, row.rmse);
    } else if (cheese) {
      centroid_cheese = std::max(centroid_cheese, row.tf_share_above[2]);
    }
  }
  EXPECT_GT(centroid_cheese, 0);
  EXPECT_GT(exact_box_rmse, 0) << "the reference is not the splat";
  EXPECT_LT(exact_box_rmse, 1e-5);
  for (const TradeoffSummary& s : r->summary)
    EXPECT_EQ(s.truth, s.mesh == "builtin:cheese,cells=8000" ? "xmpvo" : "reference");
  EXPECT_TRUE(Has(r->truth, "truth \"reference\"") && Has(r->truth, "truth \"xmpvo\""))
      << r->truth;
  ASSERT_GE(r->notes.size(), 2u);
  EXPECT_TRUE(Has(r->notes[0], "images: truth")) << r->notes[0];
  EXPECT_TRUE(Has(r->notes[1], "cells > reference_limit 5000")) << r->notes[1];
  const std::string rows = TradeoffRowsCsv(r->rows, r->tf_names);
  EXPECT_TRUE(Has(rows, ",render_ms,truth,rmse_translucent,")) << rows.substr(0, 300);
  EXPECT_TRUE(Has(TradeoffSummaryCsv(r->summary, r->tf_names), ",frame_ms,truth,"));
  EXPECT_TRUE(Has(TradeoffAccuracyChart(r.value(), 2), "truth &quot;xmpvo&quot;"));
}

TEST(TradeoffBenchTest, BruteAboveItsLimitAndAMissingVtkAreNotes) {
  TradeoffJob job;
  job.meshes = job.meshes_resolved = {"builtin:cheese,cells=8000"};
  job.methods = {ParseBenchMethod("centroid").value(), ParseBenchMethod("brute").value(),
                 ParseBenchMethod("vtk").value()};
  job.brute_limit = 10;
  job.vtk_bench = "/nonexistent/xmpvo_vtk_bench";
  job.views.count = 1;
  job.views.width = 32;
  job.views.height = 24;
  job.repeats = 1;
  job.rmse = false;
  Result<TradeoffResult> r = RunTradeoffBench(job, true);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->rows.size(), 1u);
  EXPECT_LT(r->rows[0].rmse, 0);  // not rendered
  ASSERT_EQ(r->notes.size(), 2u);
  EXPECT_TRUE(Has(r->notes[0], "brute: skipped")) << r->notes[0];
  EXPECT_TRUE(Has(r->notes[1], "vtk: skipped")) << r->notes[1];
}

TEST(SvgChartTest, Axes) {
  EXPECT_EQ(LogTicks(1, 100), (std::vector<double>{1, 2, 5, 10, 20, 50, 100}));
  EXPECT_EQ(LogTicks(0.1, 1000), (std::vector<double>{0.1, 1, 10, 100, 1000}));
  EXPECT_DOUBLE_EQ(NiceCeiling(0.37), 0.5);
  EXPECT_DOUBLE_EQ(NiceCeiling(0.021), 0.025);
  EXPECT_DOUBLE_EQ(NiceCeiling(1), 1);
  EXPECT_DOUBLE_EQ(NiceCeiling(0), 1);
  ChartSpec spec;
  spec.title = "a < b & c";
  spec.series = {SeriesStyle(0, "one"), SeriesStyle(1, "two")};
  spec.panels.push_back({"p", {{0, 1, 0.5, 2, 0.1}, {1, -1, -1, -1, 0}}});
  const std::string svg = RenderSvgChart(spec);
  EXPECT_TRUE(Has(svg, "a &lt; b &amp; c"));
  EXPECT_TRUE(Has(svg, "1 points without a finite positive time were left out"));

  // Log y: whole decades from the smallest positive value to the largest, 0 on its own line.
  spec.y_log = true;
  spec.y_percent = true;
  spec.panels = {{"p", {{0, 1, 1, 1, 0}, {1, 2, 2, 2, 0.0004}, {0, 3, 3, 3, 0.3}}}};
  const std::string log = RenderSvgChart(spec);
  for (const char* label : {">0.01%<", ">0.1%<", ">1%<", ">10%<", ">100%<", ">0<"})
    EXPECT_TRUE(Has(log, label)) << label;
  EXPECT_FALSE(Has(log, ">0.001%<"));
  spec.y_percent = false;
  spec.panels = {{"p", {{0, 1, 1, 1, 2e-7}, {1, 2, 2, 2, 3e-3}}}};
  const std::string rmse = RenderSvgChart(spec);
  for (const char* label : {">1e-7<", ">1e-4<", ">0.01<"}) EXPECT_TRUE(Has(rmse, label)) << label;
}

// The command line: a job file in, the outputs written, bad input refused with exit 2.
TEST(TradeoffCliTest, JobModeWritesItsOutputs) {
  TempDir dir;
  const std::string job = dir.Write("small.json", R"({
    "meshes": ["builtin:box,cells=2000"],
    "methods": ["centroid", "xmpvo"],
    "views": {"count": 2, "width": 32, "height": 24},
    "repeats": 1,
    "stability": {"cases": ["cycle", "box-face-planes"], "methods": ["centroid", "xmpvo"]}
  })");
  const test::CmdResult r =
      test::Xmpvo("bench " + job + " --quiet --out " + dir.path() + "/out", true);
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(Has(r.out, "| `builtin:box,cells=2000` | ")) << r.out;
  EXPECT_TRUE(Has(r.out, "reported (cycle, 3 cells")) << r.out;
  for (const char* f :
       {"tradeoff_rows.csv", "tradeoff_summary.csv", "tradeoff_time_vs_violations.svg",
        "tradeoff_time_vs_rmse.svg", "stability.md", "stability.csv"})
    EXPECT_TRUE(fs::exists(dir.path() + "/out/" + f)) << f;
}

TEST(TradeoffCliTest, BadJobsAreRefused) {
  TempDir dir;
  const std::string bad = dir.Write("bad.json", R"({"meshes": ["builtin:box"], "repeat": 3})");
  test::CmdResult r = test::Xmpvo("bench " + bad, true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_TRUE(Has(r.out, "bad.json: repeat: unknown key")) << r.out;
  r = test::Xmpvo("bench " + dir.path() + "/missing.json", true);
  EXPECT_EQ(r.status, 2) << r.out;
  const std::string good = dir.Write("good.json", R"({"meshes": ["builtin:box"]})");
  r = test::Xmpvo("bench " + good + " --meshes builtin:box", true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_TRUE(Has(r.out, "--meshes belongs to the option mode")) << r.out;
  r = test::Xmpvo("bench --out " + dir.path(), true);
  EXPECT_EQ(r.status, 2) << r.out;
  const std::string broken_mesh = dir.Write("broken.vtk", "# vtk DataFile Version 3.0\nx\n");
  const std::string job = dir.Write("broken.json", R"({"meshes": ["broken.vtk"]})");
  r = test::Xmpvo("bench " + job + " --quiet --out " + dir.path() + "/o", true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_TRUE(Has(r.out, "broken.json: meshes[0]:")) << r.out;
}

}  // namespace
}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
// `xmpvo bench --path`: its rows on a small mesh, the orders-only jobs (centroid, scratch
// audited on every frame, coherent) with their times, and a bad mesh refused.
#include "jobs/bench/path_benchmark.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "test_paths.h"

namespace xmpvo {
namespace {

TEST(PathBench, RowsPhasesAndAnAuditedJob) {
  PathBenchOptions o;
  o.meshes = {"builtin:cheese,cells=3000"};
  o.thread_counts = {1, 2};
  o.frames = 8;
  o.audit = true;
  Result<nlohmann::ordered_json> rows = RunPathBench(o);
  ASSERT_TRUE(rows.ok()) << rows.message();
  ASSERT_EQ(rows->size(), 2u);
  for (const auto& row : rows.value()) {
    EXPECT_EQ(row["frames"], 8);
    EXPECT_EQ(row["face_rebases"], 1);  // one state along the whole path
    EXPECT_GT(row["centroid_ms"].get<double>(), 0);
    EXPECT_GT(row["scratch_ms"].get<double>(), 0);
    EXPECT_GT(row["coherent_ms"].get<double>(), 0);
    const double evaluated = row["coherent_phases"]["faces_evaluated"].get<double>();
    EXPECT_GT(evaluated, 0);
    EXPECT_LE(evaluated, 1);
    EXPECT_EQ(row["scratch_phases"]["faces_evaluated"].get<double>(), 0);
    EXPECT_TRUE(row["orders_job_audited"].get<bool>());
    EXPECT_EQ(row["orders_job_violating_rays"], 0);
    EXPECT_GT(row["orders_job_fps"].get<double>(), 0);
    EXPECT_GT(row["coherent_job_fps"].get<double>(), 0);
    EXPECT_GT(row["orders_job_sort_ms"].get<double>(), 0);
    // The centroid orders-only job (the bench checks that its frames were sorted with
    // centroid) and every job's time per frame: sort (sum of the frames' sort_ms / frames)
    // and wall (pipeline / frames), with the ratios scratch / centroid.
    for (const char* job : {"centroid_job", "orders_job", "coherent_job"}) {
      const std::string k = job;
      EXPECT_GT(row[k + "_sort_ms"].get<double>(), 0) << k;
      const double wall = row[k + "_wall_ms"].get<double>(), fps = row[k + "_fps"].get<double>();
      EXPECT_GT(wall, 0) << k;
      EXPECT_NEAR(wall * fps, 1000.0, 1e-6) << k;
    }
    EXPECT_DOUBLE_EQ(row["orders_job_sort_ratio"].get<double>(),
                     row["orders_job_sort_ms"].get<double>() /
                         row["centroid_job_sort_ms"].get<double>());
    EXPECT_DOUBLE_EQ(row["orders_job_wall_ratio"].get<double>(),
                     row["orders_job_wall_ms"].get<double>() /
                         row["centroid_job_wall_ms"].get<double>());
  }
}

// A mesh file named relative to the current directory reaches the job, whose file lives
// elsewhere.
TEST(PathBench, RelativeMeshPathsReachTheJob) {
  const std::string file = test::SharedMesh("spx.vtk");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found";
  PathBenchOptions o;
  o.meshes = {std::filesystem::relative(file).string()};
  ASSERT_TRUE(std::filesystem::path(o.meshes[0]).is_relative());
  o.thread_counts = {1};
  o.frames = 3;
  Result<nlohmann::ordered_json> rows = RunPathBench(o);
  ASSERT_TRUE(rows.ok()) << rows.message();
  EXPECT_GT(rows.value()[0]["orders_job_fps"].get<double>(), 0);
}

TEST(PathBench, AMissingMeshIsAnError) {
  PathBenchOptions o;
  o.meshes = {"/nonexistent/mesh.msh"};
  o.thread_counts = {1};
  o.frames = 4;
  Result<nlohmann::ordered_json> rows = RunPathBench(o);
  ASSERT_FALSE(rows.ok());
  EXPECT_NE(rows.message().find("/nonexistent/mesh.msh"), std::string::npos) << rows.message();
}

}  // namespace
}  // namespace xmpvo

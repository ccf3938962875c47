// SPDX-License-Identifier: Apache-2.0
// `xmpvo bench --path N`: sorting along a camera path, the case flythrough jobs are. Per mesh
// and thread count, N frames on a straight line through the mesh's bounding box (from
// outside one corner to outside the opposite one, looking along it, 640 x 360, 60 degrees):
// per-frame time of centroid, of xmpvo from scratch (Sort) and of xmpvo coherent (SortAlong
// with one state along the path), where their time goes (face classification, boundary
// phase, traversal), and the frames per second of orders-only jobs (render.renderer
// "none", output.orders) along the same path through `xmpvo run`'s pipeline, sorting with
// centroid, from scratch (audited with `audit`) and coherently (`--coherent`), with each job's
// sort and wall time per frame. It prints numbers and checks two things: coherent orders
// equal the scratch ones, and each job sorted with its method.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/util/status.h"

namespace xmpvo {

struct PathBenchOptions {
  std::vector<std::string> meshes;
  std::vector<int> thread_counts;
  int frames = 96;
  bool audit = false;  // audit every frame of the (scratch) orders-only job
};

// Prints a table to stdout; returns its rows. An error is bad input (a mesh) or a coherent
// order that differs from the scratch one (a bug: the message says which frame).
Result<nlohmann::ordered_json> RunPathBench(const PathBenchOptions& options);

}  // namespace xmpvo

// SPDX-License-Identifier: Apache-2.0
// xmpvo_vtk_bench: times VTK's vtkCellCenterDepthSort (what ParaView's projected
// tetrahedra use) against xmpvo's sorters on the same meshes and views, and audits every
// order with xmpvo's Embree audit. Built only when VTK is found (optional; never needed).
//
// `xmpvo_vtk_bench --orders REQUEST.json` serves the trade-off bench (`xmpvo bench JOB.json`,
// method "vtk"): REQUEST is {"mesh": SPEC, "repeats": K, "out": FOLDER, "views": [{"eye":
// [x,y,z], "target": [x,y,z], "up": [x,y,z]}, ...]}; for view i it times K sorts, writes
// the last order to FOLDER/vtk_order_<i>.txt (an order file) and prints one JSON line
// {"view": i, "samples": [ms, ...]}. The bench audits and renders the orders itself.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <tbb/task_arena.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellCenterDepthSort.h>
#include <vtkIdTypeArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include <nlohmann/json.hpp>

#include "engine/audit/order_audit.h"
#include "engine/io/file_bytes.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/order_file.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/memory.h"
#include "engine/util/timer.h"
#include "jobs/bench/bench_util.h"

using namespace xmpvo;

namespace {

vtkNew<vtkUnstructuredGrid> ToVtk(const TetMesh& mesh) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(mesh.num_vertices());
  for (uint32_t v = 0; v < mesh.num_vertices(); ++v) points->SetPoint(v, mesh.position(v));
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  grid->Allocate(mesh.num_tets());
  for (uint32_t t = 0; t < mesh.num_tets(); ++t) {
    const vtkIdType ids[4] = {mesh.tet(t)[0], mesh.tet(t)[1], mesh.tet(t)[2], mesh.tet(t)[3]};
    grid->InsertNextCell(VTK_TETRA, 4, ids);  // cell id == tet index
  }
  return grid;
}

// A back-to-front sorter of `grid` for `camera`, returning every cell in one batch.
void SetUpSorter(vtkCellCenterDepthSort* sorter, vtkUnstructuredGrid* grid, vtkCamera* camera) {
  sorter->SetInput(grid);
  sorter->SetCamera(camera);
  sorter->SetDirectionToBackToFront();
  sorter->SetMaxCellsReturned(grid->GetNumberOfCells());
}

// One timed vtkCellCenterDepthSort traversal; the order (cell ids = tet indices) to `order`.
double TimedVtkSort(vtkCellCenterDepthSort* sorter, std::vector<uint32_t>* order) {
  Timer timer;
  sorter->InitTraversal();
  order->clear();
  while (vtkIdTypeArray* cells = sorter->GetNextCells())
    for (vtkIdType i = 0; i < cells->GetNumberOfTuples(); ++i)
      order->push_back(uint32_t(cells->GetValue(i)));
  return timer.ms();
}

int RunOrders(const char* request_path) {
  Result<std::string> text = ReadFileBytes(request_path);
  if (!text.ok()) {
    std::fprintf(stderr, "xmpvo_vtk_bench: %s\n", text.message().c_str());
    return 2;
  }
  const nlohmann::json request = nlohmann::json::parse(text.value(), nullptr, false);
  if (request.is_discarded() || !request.contains("mesh") || !request.contains("views") ||
      !request.contains("out")) {
    std::fprintf(stderr, "xmpvo_vtk_bench: %s: expected {mesh, repeats, out, views}\n",
                 request_path);
    return 2;
  }
  Result<TetMesh> mesh = LoadMesh(request["mesh"].get<std::string>());
  if (!mesh.ok()) {
    std::fprintf(stderr, "xmpvo_vtk_bench: %s\n", mesh.message().c_str());
    return 2;
  }
  vtkNew<vtkUnstructuredGrid> grid = ToVtk(mesh.value());
  const int repeats = request.value("repeats", 3);
  const std::string out = request["out"].get<std::string>();
  // One sorter for every view, as a renderer keeps it across frames: the cell centres are
  // computed once, in the untimed warm-up sort.
  vtkNew<vtkCamera> camera;
  vtkNew<vtkCellCenterDepthSort> sorter;
  SetUpSorter(sorter, grid, camera);
  std::vector<uint32_t> order;
  for (size_t v = 0; v < request["views"].size(); ++v) {
    const nlohmann::json& view = request["views"][v];
    const std::vector<double> eye = view["eye"], target = view["target"], up = view["up"];
    camera->SetPosition(eye.data());
    camera->SetFocalPoint(target.data());
    camera->SetViewUp(up.data());
    if (v == 0) TimedVtkSort(sorter, &order);
    nlohmann::json samples = nlohmann::json::array();
    for (int r = 0; r < repeats; ++r) samples.push_back(TimedVtkSort(sorter, &order));
    const std::string path = out + "/vtk_order_" + std::to_string(v) + ".txt";
    if (Status w = WriteOrderFile(mesh.value(), order, path); !w.ok()) {
      std::fprintf(stderr, "xmpvo_vtk_bench: %s\n", w.message().c_str());
      return 1;
    }
    std::printf("%s\n", nlohmann::json({{"view", v}, {"samples", samples}}).dump().c_str());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemory();  // as xmpvo does: the same allocator policy for both sides
  if (argc == 3 && std::string(argv[1]) == "--orders") return RunOrders(argv[2]);
  if (argc < 2) {
    std::fprintf(
        stderr,
        "usage: xmpvo_vtk_bench MESH [MESH...]\n"
        "Times vtkCellCenterDepthSort, xmpvo centroid and xmpvo xmpvo (1 and 2 threads) on 4\n"
        "orbit views per mesh (median of 3 each) and audits each order on a 512x288 camera.\n");
    return 2;
  }
  std::printf(
      "# xmpvo_vtk_bench on %s; ms = median of 3 sorts per view, medians over 4 views;\n"
      "# vtk_first_ms: the first sort of a fresh vtkCellCenterDepthSort (cell centres computed)\n",
      CpuName().c_str());
  std::printf("%-38s %8s %9s %12s %9s %9s %9s %8s %14s %14s\n", "mesh", "cells", "vtk_ms",
              "vtk_first_ms", "centr_ms", "xmpvo1_ms", "xmpvo2_ms", "x2/vtk", "vtk_bad_rays",
              "xmpvo_bad");
  for (int a = 1; a < argc; ++a) {
    Result<TetMesh> mesh = LoadMesh(argv[a]);
    if (!mesh.ok()) {
      std::fprintf(stderr, "xmpvo_vtk_bench: %s\n", mesh.message().c_str());
      return 2;
    }
    Result<Topology> topo = BuildTopology(mesh.value());
    if (!topo.ok()) {
      std::fprintf(stderr, "xmpvo_vtk_bench: %s\n", topo.message().c_str());
      return 2;
    }
    Result<OrderAudit> audit = OrderAudit::Create(mesh.value());
    if (!audit.ok()) {
      std::fprintf(stderr, "xmpvo_vtk_bench: %s\n", audit.message().c_str());
      return 1;
    }
    vtkNew<vtkUnstructuredGrid> grid = ToVtk(mesh.value());
    Vec3 centre;
    const std::vector<Vec3> eyes = OrbitEyes(mesh.value(), 4, &centre);
    SortParams exact, centroid;
    centroid.method = SortMethod::kCentroid;
    std::unique_ptr<VisibilitySorter> xs = MakeSorter(mesh.value(), topo.value(), exact);
    std::unique_ptr<VisibilitySorter> cs = MakeSorter(mesh.value(), topo.value(), centroid);
    std::vector<double> vtk_ms, vtk_first_ms, cen_ms, x1_ms, x2_ms;
    uint64_t vtk_bad = 0, vtk_hit = 0, x_bad = 0;
    tbb::task_arena one(1), two(2);
    for (const Vec3& eye : eyes) {
      vtkNew<vtkCamera> camera;
      camera->SetPosition(eye.data());
      camera->SetFocalPoint(centre.data());
      camera->SetViewUp(0, 0, 1);
      vtkNew<vtkCellCenterDepthSort> sorter;
      SetUpSorter(sorter, grid, camera);
      std::vector<uint32_t> order;
      std::vector<double> t_vtk, t_c, t1, t2;
      for (int r = 0; r < 3; ++r) t_vtk.push_back(TimedVtkSort(sorter, &order));
      View view;
      view.eye = eye;
      SortResult exact_result;
      for (int r = 0; r < 3; ++r) {
        two.execute([&] { t_c.push_back(cs->Sort(view).stats.sort_ms); });
        one.execute([&] { t1.push_back(xs->Sort(view).stats.sort_ms); });
        two.execute([&] {
          exact_result = xs->Sort(view);
          t2.push_back(exact_result.stats.sort_ms);
        });
      }
      vtk_first_ms.push_back(t_vtk[0]);  // a fresh sorter: the cell centres computed too
      vtk_ms.push_back(Median(t_vtk));
      cen_ms.push_back(Median(t_c));
      x1_ms.push_back(Median(t1));
      x2_ms.push_back(Median(t2));
      Camera cam;
      cam.eye = eye;
      cam.target = centre;
      cam.width = 512;
      cam.height = 288;
      cam.fov_deg = 40;
      Result<AuditResult> va = audit->Run(order, AuditRays::ForCamera(cam));
      Result<AuditResult> xa = audit->Run(exact_result.order, AuditRays::ForCamera(cam));
      if (!va.ok() || !xa.ok()) {
        std::fprintf(stderr, "xmpvo_vtk_bench: audit failed: %s\n",
                     (va.ok() ? xa : va).message().c_str());
        return 1;
      }
      vtk_bad += va->violating_rays;
      vtk_hit += va->rays_hit;
      x_bad += xa->violating_rays;
    }
    char bad[64];
    std::snprintf(bad, sizeof bad, "%llu/%llu", static_cast<unsigned long long>(vtk_bad),
                  static_cast<unsigned long long>(vtk_hit));
    std::printf("%-38s %8u %9.2f %12.2f %9.2f %9.2f %9.2f %8.3f %14s %14llu\n", argv[a],
                mesh->num_tets(), Median(vtk_ms), Median(vtk_first_ms), Median(cen_ms),
                Median(x1_ms), Median(x2_ms), Median(x2_ms) / Median(vtk_ms), bad,
                static_cast<unsigned long long>(x_bad));
    std::fflush(stdout);
  }
  return 0;
}

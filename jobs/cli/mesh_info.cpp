// SPDX-License-Identifier: Apache-2.0
#include "jobs/cli/mesh_info.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace xmpvo {

namespace {
// Rounds a time to 0.01 ms so the JSON stays readable.
double Round2(double ms) { return std::round(ms * 100.0) / 100.0; }
}  // namespace

nlohmann::ordered_json MeshInfoJson(const TetMesh& mesh, const Topology& topo, double read_ms,
                                    double topology_ms) {
  nlohmann::ordered_json j;
  j["mesh"] = mesh.source;
  j["vertices"] = mesh.num_vertices();
  j["cells"] = mesh.num_tets();
  j["input_cells"] = mesh.input_cells;
  // The volume cells of the file by shape, and the tets they became.
  nlohmann::ordered_json types = nlohmann::ordered_json::object();
  uint64_t volume_cells = 0;
  for (const auto& [name, count] : mesh.input_cell_types) {
    types[name] = count;
    volume_cells += count;
  }
  j["input_cell_types"] = types;
  j["input_volume_cells"] = volume_cells;
  j["tets_made"] = mesh.input_cells;
  j["degenerate_cells"] = mesh.degenerate_cells.size();
  j["reoriented_cells"] = mesh.reoriented_cells;
  j["ignored_elements"] = mesh.ignored_elements;
  j["boundary_facets"] = topo.num_boundary_facets();
  j["hull_facets"] = topo.num_hull_facets;
  j["nonhull_boundary_facets"] = topo.num_boundary_facets() - topo.num_hull_facets;
  j["components"] = topo.num_components;
  const auto [lo, hi] = VertexBounds(mesh);
  j["bbox"] = {{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}};
  nlohmann::ordered_json fields = nlohmann::ordered_json::array();
  for (const bool cell : {false, true})
    for (const ScalarField& f : cell ? mesh.cell_fields : mesh.fields) {
      auto [mn, mx] = std::minmax_element(f.values.begin(), f.values.end());
      fields.push_back({{"name", f.name},
                        {"data", cell ? "cell" : "point"},
                        {"min", f.values.empty() ? 0.0 : double(*mn)},
                        {"max", f.values.empty() ? 0.0 : double(*mx)}});
    }
  j["fields"] = fields;
  j["read_ms"] = Round2(read_ms);
  j["topology_ms"] = Round2(topology_ms);
  nlohmann::ordered_json degenerate = nlohmann::ordered_json::array();
  for (size_t i = 0; i < std::min<size_t>(mesh.degenerate_cells.size(), 20); ++i) {
    const DegenerateCell& d = mesh.degenerate_cells[i];
    degenerate.push_back({{"input_index", d.input_index},
                          {"cell", d.cell},
                          {"vertices", d.vertex},
                          {"kind", d.repeated_vertex ? "repeated vertex" : "zero volume"}});
  }
  j["degenerate"] = degenerate;
  j["notes"] = mesh.notes;
  return j;
}

std::string MeshInfoText(const nlohmann::ordered_json& j) {
  std::string out;
  char line[512];
  auto row = [&](const char* label, const std::string& value) {
    std::snprintf(line, sizeof line, "%-26s %s\n", label, value.c_str());
    out += line;
  };
  auto num = [](const nlohmann::ordered_json& v) { return v.dump(); };
  row("mesh", j["mesh"].get<std::string>());
  row("vertices", num(j["vertices"]));
  row("cells", num(j["cells"]) + " (of " + num(j["input_cells"]) + " tetrahedra read)");
  const bool split =
      j["input_cell_types"].size() > 1 || !j["input_cell_types"].contains("tetrahedron");
  if (split) {
    std::string kinds;
    for (const auto& [name, count] : j["input_cell_types"].items())
      kinds += (kinds.empty() ? "" : ", ") + count.dump() + " " + name;
    row("input cells", kinds + " -> " + num(j["tets_made"]) + " tetrahedra");
  }
  row("degenerate cells",
      num(j["degenerate_cells"]) +
          (j["degenerate_cells"].get<size_t>() ? " (kept out of sorting)" : ""));
  for (const auto& d : j["degenerate"])
    row("", (!split ? "input cell " + num(d["input_index"])
                    : "tet " + num(d["input_index"]) + " of input cell " + num(d["cell"])) +
                ": " + d["kind"].get<std::string>() + ", vertices " + num(d["vertices"]));
  row("re-oriented cells", num(j["reoriented_cells"]));
  row("ignored elements", num(j["ignored_elements"]) + " (lower-dimensional)");
  row("boundary facets", num(j["boundary_facets"]));
  row("  on the convex hull", num(j["hull_facets"]));
  row("  not on the hull", num(j["nonhull_boundary_facets"]));
  row("connected components", num(j["components"]));
  std::snprintf(line, sizeof line, "[%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g]",
                j["bbox"][0][0].get<double>(), j["bbox"][0][1].get<double>(),
                j["bbox"][0][2].get<double>(), j["bbox"][1][0].get<double>(),
                j["bbox"][1][1].get<double>(), j["bbox"][1][2].get<double>());
  row("bounding box", line);
  if (j["fields"].empty()) row("scalar fields", "none");
  for (const auto& f : j["fields"]) {
    std::snprintf(line, sizeof line, "%s [%.6g, %.6g], %s data",
                  f["name"].get<std::string>().c_str(), f["min"].get<double>(),
                  f["max"].get<double>(), f["data"].get<std::string>().c_str());
    row("scalar field", line);
  }
  for (const auto& n : j["notes"]) row("note", n.get<std::string>());
  std::snprintf(line, sizeof line, "%.1f ms read, %.1f ms topology", j["read_ms"].get<double>(),
                j["topology_ms"].get<double>());
  row("time", line);
  return out;
}

}  // namespace xmpvo

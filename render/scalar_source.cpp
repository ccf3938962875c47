// SPDX-License-Identifier: Apache-2.0
#include "render/scalar_source.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace xmpvo {

namespace {

constexpr const char* kDerived[] = {"x", "y", "z", "distance"};

std::string AvailableNames(const TetMesh& mesh) {
  std::string names;
  auto add = [&](const std::string& s) { names += (names.empty() ? "" : ", ") + s; };
  for (const ScalarField& f : mesh.fields) add(f.name);
  for (const ScalarField& f : mesh.cell_fields) add(f.name + " (cell data)");
  for (const char* d : kDerived) add(std::string(d) + " (derived)");
  return names;
}

// The plain mean of the incident input cells' values at each vertex (each cell once, not
// once per tet cut from it); `used` marks the vertices of some tet.
void AverageToVertices(const TetMesh& mesh, const std::vector<float>& cell_values,
                       std::vector<float>* out, std::vector<uint8_t>* used) {
  const uint32_t nv = mesh.num_vertices(), nt = mesh.num_tets();
  std::vector<double> sum(nv, 0.0);
  std::vector<uint32_t> count(nv, 0);
  if (mesh.tet_cell.empty()) {  // every tet is its own input cell
    for (uint32_t t = 0; t < nt; ++t)
      for (int k = 0; k < 4; ++k) {
        sum[mesh.tet(t)[k]] += cell_values[mesh.cell_of(t)];
        ++count[mesh.tet(t)[k]];
      }
  } else {
    // The tets of each cell together (counting sort by cell), then each cell's distinct
    // vertices once: a vertex shared by several tets of one hexahedron counts it once.
    uint32_t ncells = 0;
    for (uint32_t c : mesh.tet_cell) ncells = std::max(ncells, c + 1);
    std::vector<uint32_t> begin(size_t(ncells) + 1, 0), by_cell(nt);
    for (uint32_t c : mesh.tet_cell) ++begin[size_t(c) + 1];
    for (uint32_t c = 0; c < ncells; ++c) begin[c + 1] += begin[c];
    {
      std::vector<uint32_t> at(begin.begin(), begin.end() - 1);
      for (uint32_t t = 0; t < nt; ++t) by_cell[at[mesh.tet_cell[t]]++] = t;
    }
    std::vector<uint32_t> verts;
    for (uint32_t c = 0; c < ncells; ++c) {
      verts.clear();
      for (uint32_t i = begin[c]; i < begin[c + 1]; ++i)
        verts.insert(verts.end(), mesh.tet(by_cell[i]), mesh.tet(by_cell[i]) + 4);
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      for (uint32_t v : verts) sum[v] += cell_values[c], ++count[v];
    }
  }
  out->assign(nv, 0.0f);
  used->assign(nv, 0);
  for (uint32_t v = 0; v < nv; ++v)
    if (count[v] > 0) (*out)[v] = static_cast<float>(sum[v] / count[v]), (*used)[v] = 1;
}

}  // namespace

std::optional<CellDataMode> ParseCellDataMode(std::string_view text) {
  if (text == "constant") return CellDataMode::kConstant;
  if (text == "average") return CellDataMode::kAverage;
  return std::nullopt;
}

const char* CellDataModeName(CellDataMode mode) {
  return mode == CellDataMode::kAverage ? "average" : "constant";
}

double BoundingDiagonal(const TetMesh& mesh) {
  const auto [lo, hi] = VertexBounds(mesh);
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

Result<ScalarSource> ResolveScalar(const TetMesh& mesh, const std::string& name,
                                   std::optional<CellDataMode> cell_data) {
  ScalarSource out;
  const ScalarField* field = nullptr;
  const ScalarField* cell_field = nullptr;
  if (cell_data) {
    if (mesh.cell_fields.empty())
      return Status::Error(mesh.source + " has no cell data to render " +
                           CellDataModeName(*cell_data) +
                           " (its scalars: " + AvailableNames(mesh) + ")");
    cell_field = name.empty() ? &mesh.cell_fields.front() : mesh.cell_field(name);
    if (!cell_field)
      return Status::Error(mesh.source + " has no cell field '" + name + "'" +
                           (mesh.field(name) || name == "x" || name == "y" || name == "z" ||
                                    name == "distance"
                                ? " ('" + name + "' is point data: drop the cell-data option)"
                                : std::string()) +
                           "; available: " + AvailableNames(mesh));
  } else if (name.empty()) {
    if (!mesh.fields.empty())
      field = &mesh.fields.front();
    else if (!mesh.cell_fields.empty())
      cell_field = &mesh.cell_fields.front();
  } else {
    field = mesh.field(name);
    if (!field) cell_field = mesh.cell_field(name);
  }
  const uint32_t nv = mesh.num_vertices(), nt = mesh.num_tets();
  std::vector<uint8_t> used;  // averaged cell data: the vertices that have a value
  if (field) {
    out.name = field->name;
    out.values = field->values;
    if (out.values.size() != nv)
      return Status::Error(mesh.source + ": field '" + field->name + "' has " +
                           std::to_string(out.values.size()) + " values for " + std::to_string(nv) +
                           " vertices");
  } else if (cell_field) {
    out.name = cell_field->name;
    out.cell_data = true;
    for (uint32_t t = 0; t < nt; ++t)
      if (mesh.cell_of(t) >= cell_field->values.size())
        return Status::Error(mesh.source + ": cell field '" + cell_field->name + "' has " +
                             std::to_string(cell_field->values.size()) + " values but tet " +
                             std::to_string(t) + " is cut from cell " +
                             std::to_string(mesh.cell_of(t)));
    for (uint32_t t = 0; t < nt; ++t)
      if (!std::isfinite(cell_field->values[mesh.cell_of(t)]))
        return Status::Error(mesh.source + ": cell field '" + cell_field->name +
                             "' is not finite (NaN or infinity) in input cell " +
                             std::to_string(mesh.cell_of(t)) + "; pick another with --field");
    if (cell_data == CellDataMode::kAverage) {
      AverageToVertices(mesh, cell_field->values, &out.values, &used);
    } else {
      out.per_tet = true;
      out.values.resize(nt);
      for (uint32_t t = 0; t < nt; ++t) out.values[t] = cell_field->values[mesh.cell_of(t)];
    }
  } else {
    const std::string derived = name.empty() ? "distance" : name;
    const int axis = derived == "x" ? 0 : derived == "y" ? 1 : derived == "z" ? 2 : -1;
    if (axis < 0 && derived != "distance")
      return Status::Error(mesh.source + " has no scalar field '" + name +
                           "'; available: " + AvailableNames(mesh));
    out.name = derived;
    out.derived = true;
    out.values.resize(nv);
    const auto [lo, hi] = VertexBounds(mesh);
    const double c[3] = {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
    for (uint32_t v = 0; v < nv; ++v) {
      const double* p = mesh.position(v);
      out.values[v] = static_cast<float>(axis >= 0 ? p[axis]
                                                   : std::sqrt((p[0] - c[0]) * (p[0] - c[0]) +
                                                               (p[1] - c[1]) * (p[1] - c[1]) +
                                                               (p[2] - c[2]) * (p[2] - c[2])));
    }
  }
  out.lo = std::numeric_limits<double>::infinity();
  out.hi = -out.lo;
  for (size_t i = 0; i < out.values.size(); ++i) {
    const float x = out.values[i];
    if (!used.empty() && !used[i]) continue;
    if (!std::isfinite(x))
      return Status::Error(mesh.source + ": scalar '" + out.name +
                           "' has a non-finite value; pick another with --field");
    out.lo = std::min(out.lo, double(x));
    out.hi = std::max(out.hi, double(x));
  }
  if (!(out.lo <= out.hi)) out.lo = out.hi = 0;
  // Vertices of no tet take no part in a render; the low end keeps them inside the range.
  for (size_t i = 0; i < used.size(); ++i)
    if (!used[i]) out.values[i] = static_cast<float>(out.lo);
  return out;
}

}  // namespace xmpvo

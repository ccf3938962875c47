// SPDX-License-Identifier: Apache-2.0
#include "engine/io/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <exception>
#include <filesystem>
#include <new>

#include "engine/io/file_bytes.h"
#include "engine/io/gmsh_format.h"
#include "engine/io/plot3d_format.h"
#include "engine/io/tetgen_format.h"
#include "engine/io/ucd_format.h"
#include "engine/io/vtk_legacy_format.h"
#include "engine/io/vtu_format.h"
#include "engine/mesh/raw_mesh.h"
#include "engine/mesh/spatial_reorder.h"
#include "engine/scene/scene.h"

namespace xmpvo {

namespace {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

Result<RawMesh> ReadTetGenPair(const std::string& prefix) {
  const std::string node = prefix + ".node", ele = prefix + ".ele";
  Result<std::string> node_bytes =
      ReadFileBytes(node, [&](std::string_view head) { return CheckTetGenHead(head, node); });
  if (!node_bytes.ok()) return node_bytes.status();
  Result<std::string> ele_bytes =
      ReadFileBytes(ele, [&](std::string_view head) { return CheckTetGenHead(head, ele); });
  if (!ele_bytes.ok()) return ele_bytes.status();
  Result<RawMesh> raw = ParseTetGen(node_bytes.value(), node, ele_bytes.value(), ele);
  if (raw.ok()) raw->source = prefix + ".{node,ele}";
  return raw;
}

// A PLOT3D grid, maybe followed by ",key=value" options (plot3d_format.h); relative
// paths, the grid's and q=FILE's, are taken from the working directory.
Result<RawMesh> ReadPlot3dSpec(const std::string& spec) {
  Result<Plot3dSpec> parsed = ParsePlot3dSpec(spec);
  if (!parsed.ok()) return parsed.status();
  std::error_code ec;
  if (!std::filesystem::exists(parsed->grid, ec))
    return Status::Error(parsed->grid + ": no such file (and not a builtin: scene)");
  const std::string& q = parsed->options.q_file;
  if (!q.empty() && q != "none" && !std::filesystem::exists(q, ec))
    return Status::Error(parsed->grid + ": PLOT3D option q=" + q +
                         ": no such solution file (give q=none to read the grid alone)");
  return ReadPlot3d(parsed->grid, parsed->options);
}

Result<RawMesh> ReadRaw(const std::string& spec) {
  if (spec.rfind("builtin:", 0) == 0) return MakeScene(std::string_view(spec).substr(8));
  if (IsPlot3dGridName(spec.substr(0, spec.find(',')))) return ReadPlot3dSpec(spec);
  const std::string ext = LowerExtension(spec);
  if (ext == ".node" || ext == ".ele")
    return ReadTetGenPair(spec.substr(0, spec.size() - ext.size()));
  std::error_code ec;
  if (ext.empty() || !std::filesystem::exists(spec, ec)) {
    if (std::filesystem::exists(spec + ".node", ec)) return ReadTetGenPair(spec);
  }
  using Parser = Result<RawMesh> (*)(std::string_view, const std::string&);
  using HeadChecker = Status (*)(std::string_view, const std::string&);
  Parser parse = nullptr;
  HeadChecker head_check = nullptr;
  if (ext == ".vtk")
    parse = ParseVtkLegacy, head_check = CheckVtkLegacyHead;
  else if (ext == ".vtu" || ext == ".vts" || ext == ".vtr")
    parse = ParseVtu, head_check = CheckVtuHead;
  else if (ext == ".msh")
    parse = ParseGmsh, head_check = CheckGmshHead;
  else if (ext == ".inp")
    parse = ParseUcd, head_check = CheckUcdHead;
  if (!parse) {
    if (!std::filesystem::exists(spec, ec))
      return Status::Error(spec + ": no such file (and not a builtin: scene)");
    return Status::Error(spec + ": unknown mesh format '" + ext + "'; " + MeshFormatsHelp());
  }
  // The start of the file first: a file of the wrong kind is refused before it is read.
  Result<std::string> bytes =
      ReadFileBytes(spec, [&](std::string_view head) { return head_check(head, spec); });
  if (!bytes.ok()) return bytes.status();
  return parse(bytes.value(), spec);
}

}  // namespace

const char* MeshFormatsHelp() {
  return "meshes are read from .vtk (VTK legacy), .vtu/.vts/.vtr (VTK XML), .msh (Gmsh 2.2/4.1), .inp (AVS "
         "UCD), "
         ".node/.ele or their common prefix (TetGen), PLOT3D grids (.xyz, .bin, .x, .g, .p3d, "
         "options as GRID,key=value), or generated with "
         "builtin:SCENE[,cells=N,seed=S]";
}

Result<TetMesh> LoadMesh(const std::string& spec, const LoadOptions& options) {
  try {
    Result<RawMesh> raw = ReadRaw(spec);
    if (!raw.ok()) return raw.status();
    if (raw->source.empty()) raw->source = spec;
    Result<TetMesh> mesh = FinishMesh(std::move(raw).value());
    // Files come in whatever order their writer chose; scenes are generated slab by slab,
    // which measures faster than the Hilbert order (see LoadOptions).
    if (mesh.ok() && options.reorder && spec.rfind("builtin:", 0) != 0)
      ReorderAlongHilbertCurve(mesh.value());
    return mesh;
  } catch (const std::bad_alloc&) {
    return Status::Error(spec + ": out of memory while reading the mesh");
  } catch (const std::exception& e) {
    return Status::Error(spec + ": " + e.what());
  }
}

Status SaveMesh(const TetMesh& mesh, const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".vtk") return WriteVtkLegacy(mesh, path);
  if (ext == ".node" || ext == ".ele")
    return WriteTetGen(mesh, path.substr(0, path.size() - ext.size()));
  if (ext.empty()) return WriteTetGen(mesh, path);
  return Status::Error(path + ": cannot write '" + ext +
                       "'; write .vtk (VTK legacy) or .node/.ele (TetGen)");
}

}  // namespace xmpvo

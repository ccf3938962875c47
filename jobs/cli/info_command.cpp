// SPDX-License-Identifier: Apache-2.0
#include <cstdio>

#include "engine/io/mesh_io.h"
#include "engine/io/plot3d_format.h"
#include "engine/mesh/topology.h"
#include "engine/scene/scene.h"
#include "engine/util/timer.h"
#include "jobs/cli/commands.h"
#include "jobs/cli/mesh_info.h"

namespace xmpvo {

namespace {

std::string SceneList() {
  std::string s = "Embedded scenes (builtin:NAME[,cells=N][,seed=S][,key=value...]):\n";
  for (const SceneInfo& info : ListScenes()) s += "  " + info.name + ": " + info.description + "\n";
  return s;
}

int RunInfo(const Args& args) {
  const std::string spec = args.positional()[0];
  Timer timer;
  LoadOptions load;
  load.reorder = !args.Has("no-reorder");
  Result<TetMesh> mesh = LoadMesh(spec, load);
  if (!mesh.ok()) return BadInput(mesh.message());
  const double read_ms = timer.ms();
  timer.Reset();
  Result<Topology> topo = BuildTopology(mesh.value());
  if (!topo.ok()) return BadInput(topo.message());
  const double topology_ms = timer.ms();
  const nlohmann::ordered_json info =
      MeshInfoJson(mesh.value(), topo.value(), read_ms, topology_ms);
  if (args.Has("json"))
    std::printf("%s\n", info.dump(2).c_str());
  else
    std::fputs(MeshInfoText(info).c_str(), stdout);
  return kExitOk;
}

}  // namespace

const Command& InfoCommand() {
  static const Command command{
      {"info",
       "Read a mesh (or generate a scene), build its topology and print its summary.",
       "MESH [--json]",
       std::string("MESH is a file or builtin:SCENE; ") + MeshFormatsHelp() +
           ".\nDegenerate cells are reported and kept out of sorting; inverted cells are "
           "re-oriented.\n"
           "With --json, exactly one JSON object is printed on stdout, with keys vertices, cells,\n"
           "degenerate_cells, reoriented_cells, boundary_facets, hull_facets, components, bbox,\n"
           "fields (each with data: point or cell), read_ms, topology_ms (and a few more).\n\n"
           "PLOT3D options (GRID,key=value,..., in any MESH argument and a job's mesh.path):\n" +
           Plot3dOptionsHelp() + "\n\n" + SceneList(),
       {{"json", "", "print one JSON object instead of text"},
        {"no-reorder", "",
         "keep the file's vertex and cell order (default: Hilbert-curve order for files)"}},
       1,
       1},
      RunInfo};
  return command;
}

}  // namespace xmpvo

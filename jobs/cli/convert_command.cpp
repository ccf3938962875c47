// SPDX-License-Identifier: Apache-2.0
#include <cstdio>

#include "engine/io/mesh_io.h"
#include "jobs/cli/commands.h"

namespace xmpvo {

namespace {

int RunConvert(const Args& args) {
  if (!args.Has("out"))
    return BadInput("xmpvo convert: --out FILE is required (.vtk or .node/.ele)");
  Result<TetMesh> mesh = LoadMesh(args.positional()[0]);
  if (!mesh.ok()) return BadInput(mesh.message());
  if (Status s = SaveMesh(mesh.value(), args.Get("out")); !s.ok()) return BadInput(s.message());
  std::fprintf(stderr, "wrote %s: %u vertices, %u cells\n", args.Get("out").c_str(),
               mesh->num_vertices(), mesh->num_tets());
  return kExitOk;
}

}  // namespace

const Command& ConvertCommand() {
  static const Command command{
      {"convert",
       "Write a mesh or embedded scene as VTK legacy (for ParaView) or TetGen files.",
       "MESH --out FILE",
       "The output keeps the valid, positively oriented cells and every scalar field;\n"
       "degenerate cells are left out. FILE ending in .vtk writes VTK legacy ASCII; .node,\n"
       ".ele or no extension writes the TetGen pair PREFIX.node + PREFIX.ele.",
       {{"out", "FILE", "output file (.vtk, .node, .ele or a TetGen prefix)"}},
       1,
       1},
      RunConvert};
  return command;
}

}  // namespace xmpvo

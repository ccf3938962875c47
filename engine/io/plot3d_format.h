// SPDX-License-Identifier: Apache-2.0
// PLOT3D grid (.xyz, .bin, .x, .g, .p3d) and solution (.q) files, whole 3-D, binary: one
// block or several (multi-grid), with or without Fortran record markers, big- or
// little-endian, single or double precision, with or without IBlank. Every setting not
// forced is detected from the file, as VTK's vtkMultiBlockPLOT3DReader does: the layout
// whose header predicts the file's exact size. Blanked points (IBlank 0) leave out every
// hexahedron they touch; IBlank 1 and 2 (overset interpolation) are kept.
//
// The solution file gives per point `density`, `momentum_magnitude` (|rho u|), `energy`
// (stagnation energy per unit volume) and `pressure` = (gamma-1)(energy - |rho u|^2 /
// (2 density)); it uses the grid's layout and must have the grid's dimensions.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

struct Plot3dOptions {
  std::string q_file;  // "" = the usual name beside the grid if it exists; "none" = no solution
  std::optional<bool> big_endian, double_precision, records, iblank, multi_grid;
  int tets_per_hex = 5;  // 5 or 6 (see structured_grid.h)
  double gamma = 1.4;    // ratio of specific heats, for pressure
};

// The options for --help, one per line, indented by two spaces.
const char* Plot3dOptionsHelp();

// Sets one option from its spec key (q, endian, precision, records, iblank, blocks, split,
// gamma); an unknown key or value comes back as an error saying what is accepted.
Status SetPlot3dOption(std::string_view key, std::string_view value, Plot3dOptions& options);

// A mesh spec "GRID[,key=value...]" taken apart: the grid path and the options, each
// checked (an error names the spec and says what is accepted). A spec that is itself an
// existing file's name has no options.
struct Plot3dSpec {
  std::string grid;
  Plot3dOptions options;
  std::vector<std::pair<std::string, std::string>> items;  // the key=value options as given
};
Result<Plot3dSpec> ParsePlot3dSpec(const std::string& spec);

// The spec with a relative grid path and a relative q=FILE taken from `dir` (as a job takes
// its paths from its folder); the other options unchanged. Errors as ParsePlot3dSpec's.
Result<std::string> ResolvePlot3dSpecPaths(const std::string& spec, const std::string& dir);

// Whether `path`'s extension names a PLOT3D grid (.xyz, .bin, .x, .g, .p3d).
bool IsPlot3dGridName(const std::string& path);

// The solution file beside a grid by the usual names: NAMEq.bin for NAMExyz.bin (also
// NAME.q, NAMEq.bin), NAME.q for NAME.xyz; "" when none exists.
std::string Plot3dSolutionBeside(const std::string& grid_path);

// Parses a grid and optionally its solution (`q` empty: none).
Result<RawMesh> ParsePlot3d(std::string_view grid, const std::string& grid_name, std::string_view q,
                            const std::string& q_name, const Plot3dOptions& options);

// Reads the grid file and its solution file (options.q_file or the one beside it).
Result<RawMesh> ReadPlot3d(const std::string& grid_path, const Plot3dOptions& options);

}  // namespace xmpvo

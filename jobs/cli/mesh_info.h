// SPDX-License-Identifier: Apache-2.0
// The summary `xmpvo info` prints, as JSON (the --json contract) and as text.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"

namespace xmpvo {

// Keys: vertices, cells, degenerate_cells, reoriented_cells, boundary_facets,
// hull_facets, nonhull_boundary_facets, components, bbox [[min],[max]], fields
// [{name,data,min,max}] (data: "point", then the "cell" fields), read_ms, topology_ms, plus input_cells,
// input_cell_types {shape: count} with their sum input_volume_cells and the tets_made
// from them, ignored_elements, degenerate (first cells, with input index and kind), notes.
nlohmann::ordered_json MeshInfoJson(const TetMesh& mesh, const Topology& topo, double read_ms,
                                    double topology_ms);

std::string MeshInfoText(const nlohmann::ordered_json& info);

}  // namespace xmpvo

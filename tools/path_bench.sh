#!/usr/bin/env bash
# The 96-frame path benchmark of issue #17 on its two 1M-cell meshes: builtin:cheese and
# the Gmsh mesh t5_voids_1m.msh (made by tools/make_t5_voids_1m.sh into build/meshes when
# missing; needs gmsh and gmsh-doc). Every frame of the orders-only jobs is audited.
#   tools/path_bench.sh [XMPVO_BINARY] [extra bench options, e.g. --thread-counts 2]
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/xmpvo}"
shift || true
mesh=build/meshes/t5_voids_1m.msh
[ -f "$mesh" ] || tools/make_t5_voids_1m.sh build/meshes >/dev/null
uptime
exec "$bin" bench --path 96 --meshes "builtin:cheese,cells=1000000;$mesh" --path-audit "$@"

#!/usr/bin/env bash
# Meshes ../shared/meshes/t5_voids.geo (Gmsh tutorial t5 with its five spherical voids left
# empty) at ~1M tetrahedra, for the sorting benchmark's "real 1M-cell Gmsh mesh". Needs
# Debian's gmsh and gmsh-doc (for t5.geo): apt-get install gmsh gmsh-doc. About a minute.
#   tools/make_t5_voids_1m.sh [OUT_DIR]   (default build/meshes) -> OUT_DIR/t5_voids_1m.msh
set -euo pipefail
cd "$(dirname "$0")/.."
out_dir="${1:-build/meshes}"
geo=../shared/meshes/t5_voids.geo
t5=/usr/share/doc/gmsh-doc/doc/gmsh/tutorial/t5.geo.gz
command -v gmsh >/dev/null || { echo "$0: gmsh not found: apt-get install gmsh gmsh-doc" >&2; exit 2; }
[ -f "$t5" ] || { echo "$0: $t5 not found: apt-get install gmsh-doc" >&2; exit 2; }
[ -f "$geo" ] || { echo "$0: $geo not found (run from a checkout beside shared/)" >&2; exit 2; }
mkdir -p "$out_dir"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$geo" "$work/t5_voids.geo"
zcat "$t5" > "$work/t5.geo"
# -clscale 0.218 gives 989,833 tetrahedra with Debian 12's gmsh 4.8.4 (0.62 gives the
# 57,384 of t5_voids_50k.msh).
(cd "$work" && gmsh -3 t5_voids.geo -clscale 0.218 -nt 1 -format msh22 -o t5_voids_1m.msh >gmsh.log 2>&1) ||
  { tail -5 "$work/gmsh.log" >&2; exit 1; }
mv "$work/t5_voids_1m.msh" "$out_dir/t5_voids_1m.msh.tmp"
mv "$out_dir/t5_voids_1m.msh.tmp" "$out_dir/t5_voids_1m.msh"
echo "$out_dir/t5_voids_1m.msh"

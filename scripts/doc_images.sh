#!/usr/bin/env bash
# Renders the example images of docs/formats.md (one per blend mode, the
# isosurfaces with and without the volume, shading) from Blunt Fin, with
# the command line as built in build/. Data: TETCAST_DATA or ../shared/data.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
data=${TETCAST_DATA:-../shared/data}
mesh=(build/tetcast render "$data/bluntfin/bluntfinxyz.bin" --q "$data/bluntfin/bluntfinq.bin")
view=(--size 320 --view-dir -1,-1,-1 --background 1,1,1,1)
out=docs/images
mkdir -p "$out"
iso=1.0,1.3,2.5  # density: the free stream's edge, the shock, the stagnation region
render() {  # NAME OPTIONS...
  local name=$1
  shift
  "${mesh[@]}" "${view[@]}" "$@" -o "$out/bluntfin_$name.png" > /dev/null
  echo "$out/bluntfin_$name.png"
}
render composite
render maximum --blend maximum
render minimum --blend minimum
render average --blend average
render additive --blend additive
render isosurface --blend isosurface --iso "$iso"
render iso_with_volume --iso "$iso" --iso-opacity 0.5
render isosurface_shaded --blend isosurface --iso "$iso" --shade --ambient 0.2 --specular 0.3 --normals smooth
render composite_shaded --shade --ambient 0.3

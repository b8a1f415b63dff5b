#!/usr/bin/env bash
# tetcast beside VTK's implementation of the same algorithm
# (vtkUnstructuredGridBunykRayCastFunction, linear integrator), one thread
# each, Blunt Fin and Combustion at 512^2 and 1024^2, the same mesh (via
# tetcast convert), view, size and transfer function. Built against the VTK
# the build finds: with the set-up's packages that is ParaView's bundled
# VTK, a Debug build about 3x slower than Debian's libvtk9-dev (Release),
# and the tool says so. Debian's libvtk9-dev cannot be installed beside the
# ParaView packages; for the Release comparison build in a Debian 12 root
# with libvtk9-dev instead of ParaView (docs/performance.md, "Beside VTK"),
# then:
#   bash scripts/vtk_compare.sh
set -euo pipefail
[[ -n ${TETCAST_DATA:-} ]] && TETCAST_DATA=$(realpath -m "$TETCAST_DATA")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
data=${TETCAST_DATA:-../shared/data}
compare=build/bench/tetcast_vtk_compare
if [[ ! -x $compare ]]; then
  echo "vtk_compare.sh: no $compare (VTK was not found when building; see the comment at the top)" >&2
  exit 1
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)
echo "Machine: ${cpu:-unknown CPU}, $(nproc) hardware threads; command: bash scripts/vtk_compare.sh"
for dataset in bluntfin:bluntfin/bluntfinxyz.bin:bluntfin/bluntfinq.bin \
               combustion:combustion/combxyz.bin:combustion/combq.bin; do
  IFS=: read -r name xyz q <<<"$dataset"
  build/tetcast convert "$data/$xyz" --q "$data/$q" -o "$work/$name.vtk" 2>/dev/null
  for size in 512 1024; do
    echo
    xvfb-run -a "$compare" "$work/$name.vtk" --size "$size" --frames 5
  done
done

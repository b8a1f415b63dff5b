#!/usr/bin/env bash
# Frame times in VTK and ParaView (docs/performance.md, "In VTK and
# ParaView"): vtkTetcastVolumeMapper against VTK's Bunyk ray caster in the
# same render window and camera (bench/frame/vtk_mapper_bench.py, Blunt Fin,
# orthographic and perspective), then pvbatch with the plug-in on one and
# two MPI ranks. Needs the build (scripts/setup.sh) with ParaView found.
#   bash scripts/vtk_paraview_bench.sh [SIZE [FRAMES]]
set -euo pipefail
[[ -n ${TETCAST_DATA:-} ]] && TETCAST_DATA=$(realpath -m "$TETCAST_DATA")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
data=${TETCAST_DATA:-../shared/data}
size=${1:-1024}
frames=${2:-3}
plugin=build/lib/paraview-plugins/TetcastRepresentation/TetcastRepresentation.so
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)
echo "Machine: ${cpu:-unknown CPU}, $(nproc) hardware threads; load before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "Command: bash scripts/vtk_paraview_bench.sh $size $frames"
PYTHONPATH=build/python xvfb-run -a /usr/bin/python3 bench/frame/vtk_mapper_bench.py "$data" "$size" "$frames"
mpi_flags=(--oversubscribe)
((EUID == 0)) && mpi_flags+=(--allow-run-as-root)
for ranks in 1 2; do
  line=$(timeout 600 xvfb-run -a mpirun "${mpi_flags[@]}" -np "$ranks" pvbatch paraview/tests/pvbatch_tetcast.py \
           "$plugin" "$data/bluntfin/bluntfinxyz.bin" Density /tmp/tetcast_bench_$ranks.png "$size" "$size" \
           "$frames" 2>/dev/null | grep frame_seconds)
  echo "pvbatch, $ranks rank(s), Blunt Fin, ${size}x${size}, perspective: ${line#frame_seconds } s per frame"
done
echo "Load after: $(cut -d' ' -f1-3 /proc/loadavg)"

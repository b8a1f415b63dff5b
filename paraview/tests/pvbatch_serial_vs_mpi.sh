#!/usr/bin/env bash
# pvbatch_serial_vs_mpi.sh PLUGIN SCRIPT_DIR OUT_DIR
#
# Shows the SPX sample (TETCAST_DATA or ../shared/data beside the source
# tree) as a tetcast volume in pvbatch, once on one rank and once under
# `mpirun -np 2`, and requires the two screenshots to agree within 40 dB
# PSNR. Exit 77 (skipped) without the data, pvbatch, mpirun or xvfb-run.
# pvbatch under MPI and a shared Xvfb hangs at start-up now and then: each
# run has a time limit and one retry.
set -u
plugin=$1 scripts=$2 out=$3
source_dir=$(cd "$scripts/../.." && pwd)
data=${TETCAST_DATA:-$source_dir/../shared/data}/spx/spx.vtk
for program in pvbatch mpirun xvfb-run; do
  command -v "$program" >/dev/null || { echo "skipped: no $program"; exit 77; }
done
[[ -f $data ]] || { echo "skipped: no $data"; exit 77; }
mkdir -p "$out"
mpi_flags=(--oversubscribe)
((EUID == 0)) && mpi_flags+=(--allow-run-as-root)

run() {
  local attempt
  for attempt in 1 2; do
    if timeout 240 xvfb-run -a "$@"; then return 0; fi
    echo "run $attempt of: $* failed or timed out"
  done
  return 1
}

rm -f "$out/one_rank.png" "$out/two_ranks.png"
# The mapper logs each mesh it prepares: under MPI, one per rank, each a
# part of the whole (ParaView redistributes the data for ordered compositing).
export TETCAST_VTK_LOG=1
run pvbatch "$scripts/pvbatch_tetcast.py" "$plugin" "$data" scalars "$out/one_rank.png" 2>"$out/one_rank.log" || exit 1
run mpirun "${mpi_flags[@]}" -np 2 pvbatch "$scripts/pvbatch_tetcast.py" "$plugin" "$data" scalars \
  "$out/two_ranks.png" 2>"$out/two_ranks.log" || exit 1
grep -h "vtkTetcastVolumeMapper: prepared" "$out/one_rank.log" "$out/two_ranks.log"
whole=$(sed -n 's/.*prepared \([0-9]*\) tets.*/\1/p' "$out/one_rank.log" | tail -n 1)
pieces=($(sed -n 's/.*prepared \([0-9]*\) tets.*/\1/p' "$out/two_ranks.log"))
if ((${#pieces[@]} < 2)); then echo "FAILED: under two ranks, ${#pieces[@]} rank(s) rendered"; exit 1; fi
for piece in "${pieces[@]}"; do
  if ((piece == 0 || piece >= whole)); then
    echo "FAILED: a rank rendered $piece tets of $whole: the data was not split between the ranks"; exit 1
  fi
done
exec /usr/bin/python3 "$scripts/compare_images.py" "$out/one_rank.png" "$out/two_ranks.png" 40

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
run pvbatch "$scripts/pvbatch_tetcast.py" "$plugin" "$data" scalars "$out/one_rank.png" || exit 1
run mpirun "${mpi_flags[@]}" -np 2 pvbatch "$scripts/pvbatch_tetcast.py" "$plugin" "$data" scalars \
  "$out/two_ranks.png" || exit 1
exec /usr/bin/python3 "$scripts/compare_images.py" "$out/one_rank.png" "$out/two_ranks.png" 40

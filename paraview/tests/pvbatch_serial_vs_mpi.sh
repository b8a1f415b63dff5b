#!/usr/bin/env bash
# pvbatch_serial_vs_mpi.sh PLUGIN SCRIPT_DIR OUT_DIR
#
# Shows the SPX sample (TETCAST_DATA or ../shared/data beside the source
# tree) as a tetcast volume in pvbatch, once on one rank and once under
# `mpirun -np 2`, with a perspective and a parallel camera, and requires
# the two screenshots to agree within 40 dB PSNR and both ranks to have
# rendered a part of the mesh. Exit 77 (skipped) without the data, pvbatch, mpirun or xvfb-run.
# pvbatch under MPI and a shared Xvfb hangs at start-up now and then, and
# a window now and then loses its display when other Xvfb servers start at
# the same time: each run has a time limit and two retries, and looks for a
# free display from a random number on.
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
  for attempt in 1 2 3; do
    # (Xvfb's own messages go to $out/xvfb.log; -noreset as in xvfb_retry.sh)
    local status=0
    timeout 120 xvfb-run -n $((100 + RANDOM % 800)) -a -e "$out/xvfb.log" -s "-screen 0 1280x1024x24 -noreset" "$@" ||
      status=$?
    ((status == 0)) && return 0
    echo "run $attempt of: $* exited with $status (124: timed out); Xvfb said: $(tail -n 3 "$out/xvfb.log" 2>/dev/null)"
  done
  return 1
}

# The mapper logs each mesh it prepares: under MPI, one per rank, each a
# part of the whole (ParaView redistributes the data for ordered compositing).
export TETCAST_VTK_LOG=1
compare() {  # PROJECTION
  local p=$1
  rm -f "$out/one_rank_$p.png" "$out/two_ranks_$p.png"
  run pvbatch "$scripts/pvbatch_tetcast.py" "$plugin" "$data" scalars "$out/one_rank_$p.png" 400 300 0 "$p" \
    2>"$out/one_rank_$p.log" || return 1
  run mpirun "${mpi_flags[@]}" -np 2 pvbatch "$scripts/pvbatch_tetcast.py" "$plugin" "$data" scalars \
    "$out/two_ranks_$p.png" 400 300 0 "$p" 2>"$out/two_ranks_$p.log" || return 1
  # ParaView 5.11 passes data between ranks as XML, which Debian 12's
  # expat security updates (2.5.0-1+deb12u2, its CVE-2023-52425 fix, and
  # later) no longer parse ("junk after document element"; VTK issue
  # 19258): the ranks then never
  # get their pieces. That is the system's defect, not the plug-in's: say
  # so and skip, rather than compare an image ParaView could not make.
  if grep -q "Error parsing XML in stream" "$out/two_ranks_$p.log"; then
    echo "skipped: this system's expat breaks ParaView's passing of data between ranks:"
    grep -m1 "Error parsing XML in stream" "$out/two_ranks_$p.log"
    exit 77
  fi
  grep -h "vtkTetcastVolumeMapper: prepared" "$out/one_rank_$p.log" "$out/two_ranks_$p.log"
  local whole pieces piece
  whole=$(sed -n 's/.*prepared \([0-9]*\) tets.*/\1/p' "$out/one_rank_$p.log" | tail -n 1)
  pieces=($(sed -n 's/.*prepared \([0-9]*\) tets.*/\1/p' "$out/two_ranks_$p.log"))
  if ((${#pieces[@]} < 2)); then echo "FAILED ($p): under two ranks, ${#pieces[@]} rank(s) rendered"; return 1; fi
  for piece in "${pieces[@]}"; do
    if ((piece == 0 || piece >= whole)); then
      echo "FAILED ($p): a rank rendered $piece tets of $whole: the data was not split between the ranks"
      return 1
    fi
  done
  echo "$p projection, one rank against two:"
  /usr/bin/python3 "$scripts/compare_images.py" "$out/one_rank_$p.png" "$out/two_ranks_$p.png" 40
}
compare perspective || exit 1
compare parallel || exit 1

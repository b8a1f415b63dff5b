#!/usr/bin/env bash
# Frame time by camera on Blunt Fin: the fitted orthographic view, the same
# framing by a perspective scene camera (30 degrees, from the same side),
# and a perspective camera inside the mesh (the near zone). Medians of
# `tetcast render --stats-json` over several runs. Prints Markdown.
#   bash scripts/camera_bench.sh [runs, default 5] [extra render options]
# Needs a build (bash scripts/setup.sh) and the data in TETCAST_DATA or ../shared/data.
set -euo pipefail
[[ -n ${TETCAST_DATA:-} ]] && TETCAST_DATA=$(realpath -m "$TETCAST_DATA")
[[ -n ${TETCAST_CLI:-} ]] && TETCAST_CLI=$(realpath -m "$TETCAST_CLI")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cli=${TETCAST_CLI:-build/tetcast}
data=${TETCAST_DATA:-../shared/data}
runs=${1:-5}
shift || true
[[ -x $cli ]] || { echo "camera_bench.sh: no $cli; run bash scripts/setup.sh first" >&2; exit 1; }
mesh=("$data/bluntfin/bluntfinxyz.bin" --q "$data/bluntfin/bluntfinq.bin")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
field() { sed -n "s/^ *\"$1\": \([^,]*\),\{0,1\}\$/\1/p" "$2"; }
median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }

# Blunt Fin's bounding box centre is (3.27, 4.16, 2.86) and half its
# diagonal 12.4: at 30 degrees a camera 12.4 / tan(15 deg) = 46.3 away
# along (1, 1, 1) frames it as the fitted view does.
declare -A cameras=(
  [orthographic]="--view-dir -1,-1,-1"
  [perspective]="--position 30.0,30.9,29.6 --focal-point 3.27,4.16,2.86 --view-up 0,0,1"
  [inside]="--position 0,3,2 --focal-point 10,3,2 --view-angle 60"
)
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)
echo "Machine: ${cpu:-unknown CPU}, $(nproc) hardware threads; load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "Command: bash scripts/camera_bench.sh $runs${*:+ $*} (medians of $runs runs, seconds)"
echo
echo "| camera | size | active px | near-zone px | samples | Prep.II | visibility | ray casting | total |"
echo "|---|---|---|---|---|---|---|---|---|"
for size in 512 1024; do
  for name in orthographic perspective inside; do
    # shellcheck disable=SC2086
    for ((k = 0; k < runs; ++k)); do
      "$cli" render "${mesh[@]}" --size "$size" ${cameras[$name]} "$@" -o "$work/frame.png" \
          --stats-json "$work/$k.json" 2>/dev/null
    done
    med() { for ((k = 0; k < runs; ++k)); do field "$1" "$work/$k.json"; done | median; }
    echo "| $name | ${size}² | $(field active_pixels "$work/0.json") | $(field near_zone_pixels "$work/0.json") |" \
         "$(field samples "$work/0.json") | $(med prep2_s) | $(med visibility_s) | $(med raycast_s) | $(med total_s) |"
  done
done

#!/usr/bin/env bash
# Table 2 of Bunyk, Kaufman & Silva (1997) for this machine: seconds per
# stage and memory when rendering Blunt Fin and Combustion at 128^2 to
# 1024^2, from `tetcast render --stats-json`. Prints Markdown.
#   bash scripts/table2.sh [extra render options, e.g. --threads 1 --integrator paper]
# Needs a build (bash scripts/setup.sh) and the datasets in TETCAST_DATA
# or ../shared/data.
set -euo pipefail
# Paths given in the environment are relative to where the script was started.
[[ -n ${TETCAST_DATA:-} ]] && TETCAST_DATA=$(realpath -m "$TETCAST_DATA")
[[ -n ${TETCAST_CLI:-} ]] && TETCAST_CLI=$(realpath -m "$TETCAST_CLI")
cd "$(dirname "${BASH_SOURCE[0]}")/.."

cli=${TETCAST_CLI:-build/tetcast}
data=${TETCAST_DATA:-../shared/data}
view_dir=-1,-1,-1   # the default view, also that of the benchmarks (bench/bench_common.hpp)
sizes=(128 256 512 1024)

[[ -x $cli ]] || { echo "table2.sh: no $cli; run bash scripts/setup.sh first" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failed=0

# The value of "key" in the flat JSON that --stats-json writes.
field() { sed -n "s/^ *\"$1\": \([^,]*\),\{0,1\}\$/\1/p" "$2"; }

cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)
echo "Machine: ${cpu:-unknown CPU}, $(nproc) hardware threads, $(uname -sr)"
echo
echo "Command: bash scripts/table2.sh${*:+ $*}"
echo
echo "Each row: \`$cli render MESH --q Q --size N --view-dir $view_dir${*:+ $*}\`. Times in seconds:"
echo "Prep.I once per mesh; total = Prep.II + visibility + ray casting of one frame."
echo "MB = prepared mesh + per-frame data (MiB), B/tet the same per tet; RSS = peak resident size of the process (MiB)."
echo
echo "| dataset | image | kernels | active px | Prep.I | Prep.II | visibility | ray casting | total | MB | B/tet | RSS | samples | degenerate | fallback | lost |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for dataset in "Blunt Fin:bluntfin/bluntfinxyz.bin:bluntfin/bluntfinq.bin" \
               "Combustion:combustion/combxyz.bin:combustion/combq.bin"; do
  IFS=: read -r label xyz q <<<"$dataset"
  if [[ ! -f $data/$xyz || ! -f $data/$q ]]; then
    echo "table2.sh: skipping $label: no $data/$xyz or $data/$q" >&2
    continue
  fi
  for n in "${sizes[@]}"; do
    json=$work/stats.json
    rm -f "$json"
    if ! "$cli" render "$data/$xyz" --q "$data/$q" -o "$work/image.png" --size "$n" \
        --view-dir "$view_dir" --stats-json "$json" "$@" 2>"$work/log"; then
      # One row saying so, the reason on stderr, and on to the next dataset.
      grep -v 'warning' "$work/log" >&2 || true
      echo "| $label | ${n}² | failed (see stderr) ||||||||||||||"
      failed=1
      continue 2
    fi
    printf '| %s | %d² | %s | %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.1f | %.1f | %.1f | %s | %s | %s | %s |\n' \
      "$label" "$n" "$(field isa "$json" | tr -d '"')" "$(field active_pixels "$json")" "$(field prep1_s "$json")" \
      "$(field prep2_s "$json")" "$(field visibility_s "$json")" "$(field raycast_s "$json")" \
      "$(field total_s "$json")" "$(awk "BEGIN { print $(field render_bytes "$json") / 1048576 }")" \
      "$(field bytes_per_tet "$json")" \
      "$(awk "BEGIN { print $(field peak_rss_bytes "$json") / 1048576 }")" \
      "$(field samples "$json")" "$(field degenerate_pixels "$json")" "$(field fallback_pixels "$json")" \
      "$(field lost_pixels "$json")"
  done
done
exit "$failed"

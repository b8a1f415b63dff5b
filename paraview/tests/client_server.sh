#!/usr/bin/env bash
# client_server.sh PLUGIN SCRIPT_DIR OUT_DIR
#
# Starts a pvserver on a free port and runs client_server.py in pvpython
# against it (both under one Xvfb server, with xvfb_retry.sh's retries): the
# plug-in loaded on both sides, as docs/vtk-paraview.md says, must render
# SPX. Exit 77 (skipped) without the data, pvserver, pvpython or xvfb-run.
set -u
plugin=$1 scripts=$2 out=$3 step=${4:-}
source_dir=$(cd "$scripts/../.." && pwd)
data=${TETCAST_DATA:-$source_dir/../shared/data}/spx/spx.vtk
for program in pvserver pvpython xvfb-run; do
  command -v "$program" >/dev/null || { echo "skipped: no $program"; exit 77; }
done
[[ -f $data ]] || { echo "skipped: no $data"; exit 77; }
mkdir -p "$out"
# One session (this script again, under Xvfb): a server on a random port,
# the client, then the server stopped.
if [[ $step == session ]]; then
  port=$((20000 + RANDOM % 20000))
  pvserver --server-port=$port >"$out/server.log" 2>&1 &
  server=$!
  sleep 3
  timeout 120 pvpython "$scripts/client_server.py" "$plugin" "$data" "$out/client_server.png" $port
  status=$?
  # pvserver's SIGTERM handler has hung now and then (the session stuck
  # in `wait` until the test's timeout): 10 s to exit, then SIGKILL.
  kill $server 2>/dev/null
  (sleep 10 && kill -9 $server 2>/dev/null) &
  killer=$!
  wait $server 2>/dev/null
  kill $killer 2>/dev/null
  exit $status
fi
exec bash "$source_dir/vtk/tests/xvfb_retry.sh" bash "$0" "$plugin" "$scripts" "$out" session

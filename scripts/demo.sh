#!/usr/bin/env bash
# Builds tetcast and renders the built-in demo mesh to demo.png.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
build/tetcast render --demo -o demo.png --size 512 --stats-json demo_stats.json
echo "demo: image $PWD/demo.png, statistics $PWD/demo_stats.json"

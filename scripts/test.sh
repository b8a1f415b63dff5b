#!/usr/bin/env bash
# Builds tetcast and runs the whole test suite; exits with ctest's status.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
exec ctest --test-dir build --output-on-failure -j2

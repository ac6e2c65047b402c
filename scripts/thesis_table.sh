#!/usr/bin/env bash
# Regenerates docs/thesis_table.md: the thesis' Table 2 runs with our engine fitting.
# Usage: scripts/thesis_table.sh [DATA_DIR]   (default tests/fixtures/data; builds the release
# binary first; docs/data_sources.md lists the files and their public sources)
set -euo pipefail
DATA=()
[ $# -ge 1 ] && DATA=("$(realpath "$1")")   # before the cd: relative to the caller's directory
cd "$(dirname "$0")/.."
cargo build --release --bin obstacle_forecaster
exec python3 scripts/eval_tables.py thesis "${DATA[@]}"

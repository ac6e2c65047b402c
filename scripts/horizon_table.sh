#!/usr/bin/env bash
# Regenerates docs/horizon_table.md: every method on every trajectory of a data folder.
# Usage: scripts/horizon_table.sh [DATA_DIR]   (default tests/fixtures/data, which holds a subset;
# docs/data_sources.md lists every file of the full table and its public source)
set -euo pipefail
DATA=()
[ $# -ge 1 ] && DATA=("$(realpath "$1")")   # before the cd: relative to the caller's directory
cd "$(dirname "$0")/.."
cargo build --release --bin obstacle_forecaster
exec python3 scripts/eval_tables.py horizon "${DATA[@]}"

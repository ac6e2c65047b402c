#!/usr/bin/env bash
# Regenerates docs/thesis_table.md: the thesis' Table 2 runs with our engine fitting.
# Usage: scripts/thesis_table.sh   (from anywhere; builds the release binary first)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin obstacle_forecaster
exec python3 scripts/eval_tables.py thesis

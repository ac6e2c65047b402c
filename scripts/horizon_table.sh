#!/usr/bin/env bash
# Regenerates docs/horizon_table.md: every method on every trajectory of ../shared/data (seed + real).
# Usage: scripts/horizon_table.sh   (from anywhere; builds the release binary first)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin obstacle_forecaster
exec python3 scripts/eval_tables.py horizon

#!/usr/bin/env bash
# Load benchmark of the live node: 100 obstacles x 50 Hz, 10 Hz refits, node pinned to one core.
#   scripts/bench_node.sh                       # 60 s, clean inputs
#   OF_LOAD_SECONDS=600 OF_LOAD_BAD=0.05 scripts/bench_node.sh   # 10 min soak, 5 % bad inputs
# Needs root (unshare -n) and 2 cores (node on CPU 0, load generator on CPU 1). Prints a JSON report
# (also written to $OF_LOAD_REPORT when set). See benches/node_load.rs.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo bench --bench node_load -- --bench

#!/usr/bin/env bash
# The simulator tuning set: every scenario recorded with the default sensor model (50 Hz, 1 cm
# noise, 2 ms stamp jitter, 1 % dropouts, 0.2 % outliers) at seeds 11, 12 and 13, scored with the
# horizon protocol. Seed 7 is the held-out check (scripts/sim_heldout.sh) and is never used here.
# Prints, per scenario, wsindy's ADE@1 over the best of cv-kf / ca-kf / hold for each seed, their
# geometric mean and wsindy's 90 % coverage; then the geometric mean over all 27 recordings.
# Usage: scripts/sim_tuning.sh [CONFIG.yaml]   (a ROS 2 parameter file for `eval --config`)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin obstacle_forecaster >&2
B=target/release/obstacle_forecaster
T=target/sim_tuning
SC="uav_takeoff uav_takeoff_circle_land uav_abrupt uav_square uav_figure8 uav_hover_wind projectile frisbee pedestrian"
mkdir -p "$T"
for s in 11 12 13; do
  for sc in $SC; do
    if [ ! -s "$T/$sc-$s.base.jsonl" ]; then
      rm -rf "$T/$sc-$s"
      "$B" simulate --scenario "$sc" --out "$T/$sc-$s" --csv --seed "$s" > /dev/null
      f=$(ls "$T/$sc-$s"/*_pose.csv | grep -v truth)
      "$B" eval "$f" --protocol horizon --method cv-kf --json > "$T/$sc-$s.base.jsonl"
      "$B" eval "$f" --protocol horizon --method ca-kf --json >> "$T/$sc-$s.base.jsonl"
      "$B" eval "$f" --protocol horizon --method hold --json >> "$T/$sc-$s.base.jsonl"
    fi
  done
done
CFG=()
[ $# -ge 1 ] && CFG=(--config "$1")
for s in 11 12 13; do
  for sc in $SC; do
    f=$(ls "$T/$sc-$s"/*_pose.csv | grep -v truth)
    "$B" eval "$f" --protocol horizon --method wsindy --json "${CFG[@]}" > "$T/$sc-$s.wsindy.jsonl"
  done
done
python3 - "$T" $SC <<'PY'
import json, math, sys
T, scenarios = sys.argv[1], sys.argv[2:]
every = []
print("| scenario | seed 11 | seed 12 | seed 13 | geometric mean | wsindy cov90 |")
print("|---|---|---|---|---|---|")
for sc in scenarios:
    rs, cov = [], []
    for seed in (11, 12, 13):
        base = min(json.loads(l)["ade_1"] for l in open(f"{T}/{sc}-{seed}.base.jsonl") if l.strip())
        w = json.loads(open(f"{T}/{sc}-{seed}.wsindy.jsonl").readline())
        rs.append(w["ade_1"] / base)
        cov.append(100 * w["coverage90"])
    every += rs
    g = math.exp(sum(map(math.log, rs)) / len(rs))
    print(f"| {sc} | " + " | ".join(f"{r:.2f}" for r in rs) + f" | {g:.3f} | " + " / ".join(f"{c:.1f}" for c in cov) + " |")
g = math.exp(sum(map(math.log, every)) / len(every))
print(f"\nAll {len(every)} recordings: geometric mean {g:.3f}, <= 1.1 x on {sum(r <= 1.1 for r in every)}, worst {max(every):.2f} x.")
PY

#!/usr/bin/env bash
# Builds and runs the fuzz targets on the stable toolchain (see fuzz/README.md).
#
#   fuzz/run.sh build                      build every target (instrumented, release + checks)
#   fuzz/run.sh run TARGET RUNS [ARGS…]    fuzz one target for RUNS executions (libFuzzer ARGS)
#   fuzz/run.sh ci RUNS                    build, then every target for RUNS executions each;
#                                          fails on the first crash, leak, timeout or OOM
#
# The corpus of TARGET lives in fuzz/corpus/TARGET (created and seeded from the repository's
# fixtures when missing); crashes are written to fuzz/artifacts/TARGET/; fuzz/regressions/TARGET
# holds the inputs that crashed it once (each also a test in tests/hostile_inputs.rs).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(dirname "$here")"
host="$(rustc -vV | sed -n 's/^host: //p')"
target_dir="${FUZZ_TARGET_DIR:-$here/target}"   # FUZZ_TARGET_DIR: build elsewhere
bin_dir="$target_dir/$host/release"
targets=(csv params_file ros_args cdr mcap)

# The flags cargo-fuzz passes, all stable rustc options (no -Z): libFuzzer's coverage
# instrumentation (inline 8-bit counters, PC table, comparison tracing). `--target` keeps them
# off build scripts and proc macros. No sanitizer: the code under test is safe Rust.
flags=(
  --cfg fuzzing
  -Cpasses=sancov-module
  -Cllvm-args=-sanitizer-coverage-level=4
  -Cllvm-args=-sanitizer-coverage-inline-8bit-counters
  -Cllvm-args=-sanitizer-coverage-pc-table
  -Cllvm-args=-sanitizer-coverage-trace-compares
  -Cforce-frame-pointers
)

# Not --locked: fuzz/Cargo.lock starts from the project's lock and cargo adds what a new
# dependency of the project needs (the main build's --locked check stays the project's).
build() {
  RUSTFLAGS="${flags[*]}" cargo build --release --manifest-path "$here/Cargo.toml" \
    --target "$host" --target-dir "$target_dir" --bins
}

# Seeds: the repository's own example inputs (nothing is downloaded).
seed() {
  local t=$1 dir="$here/corpus/$1"
  [ -d "$dir" ] && [ -n "$(ls -A "$dir")" ] && return 0
  mkdir -p "$dir"
  case $t in
    csv)
      cp "$repo"/tests/fixtures/data/*.csv "$repo"/tests/fixtures/data/*.txt "$dir"/
      cp "$repo"/tests/fixtures/bags/seed_csv/*.csv "$dir"/ ;;
    params_file)
      cp "$repo"/config/*.yaml "$dir"/
      cp "$repo"/tests/interop/interop_params.yaml "$dir"/ ;;
    ros_args)
      printf -- '--ros-args\0-p\0obstacle_topics:=[/a/pose, /b/pose]\0-p\0horizon:=2.5\0-r\0__ns:=/robot\0-r\0__node:=fc' > "$dir/a"
      printf -- '--ros-args\0-p\0obstacle_topics:=["/uav/pose"]\0-p\0obstacle_types:=[Odometry]\0-p\0obstacle_forecaster:time_step:=0.05\0--\0--ros-args\0-r\0uav/pose:=/mocap/uav' > "$dir/b"
      printf -- '--ros-args\0-p\0obstacle_topics:=[p1/pose]\0-p\0obstacle_ids:=[p1]\0-p\0use_sim_time:=true\0-p\0publish_markers:=no\0--log-level\0debug\0-p\0ensemble_members:=0x10' > "$dir/c" ;;
    cdr)
      # Type selector byte (0 PoseStamped, 1 PoseWithCovarianceStamped, 2 Odometry,
      # 3 PointStamped, 4 TFMessage, 5 Clock) + payload, from the fixture bags' messages.
      cp "$here"/seeds/cdr/* "$dir"/ ;;
    mcap)
      cp "$repo"/tests/fixtures/bags/rosbag2_*/*.mcap "$repo"/tests/fixtures/hostile/*.mcap "$dir"/ ;;
  esac
}

run() {
  local t=$1 runs=$2
  shift 2
  seed "$t"
  mkdir -p "$here/artifacts/$t"
  # -rss_limit_mb: an input that makes the process hold more than 1 GB is a crash (the
  # project's bound for any input is 300 MB; libFuzzer itself adds its corpus on top).
  # -max_len: long enough for several records or rows; the fixture files above it are cut.
  local max_len=8192
  [ "$t" = mcap ] && max_len=65536
  # fuzz/regressions/TARGET: the inputs that once crashed the target, run first (read, never
  # written: new units go to the corpus).
  "$bin_dir/$t" "$here/corpus/$t" "$here/regressions/$t" -runs="$runs" -timeout=10 -rss_limit_mb=1024 -max_len=$max_len \
    -artifact_prefix="$here/artifacts/$t/" -print_final_stats=1 "$@"
}

case "${1:-}" in
  build) build ;;
  run) run "${2:?target}" "${3:?runs}" "${@:4}" ;;
  ci)
    runs="${2:?runs}"
    build
    for t in "${targets[@]}"; do
      echo "==> fuzz $t ($runs runs)"
      run "$t" "$runs"
    done ;;
  *) sed -n '2,9p' "$0"; exit 2 ;;
esac

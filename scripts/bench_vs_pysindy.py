#!/usr/bin/env python3
"""Side by side: a re-implementation of the thesis pipeline on PySINDy 2.1.0 (a script given
with --ref; not shipped in this repository) against our engine (`obstacle_forecaster eval --protocol thesis-* --method wsindy`) on the same
files and presets. Prints, per run, both mean RMSEs, cycles, empty models and the time per cycle,
and the per-cycle speed ratio (reference ms per cycle / ours). Goal: >= 1000x.

Usage (from the repository root):
    python3 scripts/bench_vs_pysindy.py --ref PYSINDY_REFERENCE.py [--data DATA_DIR]
        [--ref-impl fast|pysindy] [--bin target/release/obstacle_forecaster]

DATA_DIR (default tests/fixtures/data) holds the files of docs/data_sources.md, nested or flat.

The reference runs in its own venv (created on first use under target/pysindy-ref-venv with the
versions its README pins). Its time per cycle is its own `ms_per_cycle` (wall time of one whole
cycle: AICc grid, 20-member ensemble, odeint); ours is the mean wall time of `forecast()` (refit +
forecast of every member), measured by `eval` with std::time::Instant. Only standard-library
Python here.
"""
import argparse, json, os, re, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "target", "pysindy-ref-venv")
PINS = ["pysindy==2.1.0", "numpy==2.3.5", "scipy==1.17.1", "scikit-learn==1.9.1"]
# (label, file under DATA_DIR (or 'projectile'), preset, our protocol, time unit, noise)
RUNS = [
    ("UAV takeoff", "seed/UAV_Gazebo_data/UAV_takeoff.txt", "gazebo", "thesis-gazebo", "ms", 0.0),
    ("UAV takeoff+circle", "seed/UAV_Gazebo_data/UAV_takeoff_circle.txt", "gazebo", "thesis-gazebo", "ms", 0.0),
    ("frisbee dense 0%", "seed/generated/Frisbee_frispy_dense.csv", "frisbee", "thesis-frisbee", "s", 0.0),
    ("frisbee dense 2%", "seed/generated/Frisbee_frispy_dense.csv", "frisbee", "thesis-frisbee", "s", 0.02),
    ("projectile 0%", "projectile", "projectile", "thesis-projectile", "s", 0.0),
    ("projectile 2%", "projectile", "projectile", "thesis-projectile", "s", 0.02),
]


def venv_python():
    py = os.path.join(VENV, "bin", "python")
    stamp = os.path.join(VENV, ".installed")
    if not (os.path.exists(stamp) and open(stamp).read() == "\n".join(PINS)):
        subprocess.run([sys.executable, "-m", "venv", VENV], check=True)
        subprocess.run([py, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", *PINS], check=True)
        open(stamp, "w").write("\n".join(PINS))
    return py


def locate(data, rel):
    """`rel` under `data`, nested or flat; 'projectile' is built in."""
    if rel == "projectile":
        return rel
    for p in (os.path.join(data, rel), os.path.join(data, os.path.basename(rel))):
        if os.path.isfile(p):
            return p
    return None


def run_ref(py, ref, path, preset, noise, impl):
    cmd = [py, "-W", "ignore", ref, path, "--preset", preset, "--noise", str(noise), "--impl", impl, "-v"]
    t0 = time.time()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=os.path.dirname(ref)).stdout
    summary = [l for l in out.splitlines() if "ms_per_cycle=" in l][-1]
    kv = dict(re.findall(r"(\w+)=([^\s]+)", summary))
    # per-cycle times of the verbose lines (whole ms), for the median
    cyc = sorted(float(m) for m in re.findall(r"^\s+start=.* ms=(\d+)$", out, re.M))
    return dict(rmse=float(kv["mean_rmse"]), cycles=int(kv["cycles"]), empty=int(kv["empty_models"]),
                ms=float(kv["ms_per_cycle"]), p50=median(cyc), wall=time.time() - t0)


def median(v):
    if not v:
        return float("nan")
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def run_ours(binary, path, protocol, unit, noise):
    cmd = [binary, "eval", path, "--time-unit", unit, "--protocol", protocol, "--method", "wsindy",
           "--noise", str(noise), "--json"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    v = json.loads(out.splitlines()[0])
    return dict(rmse=v["rmse"], cycles=v["cycles"], empty=v["empty_models"], ms=v["refit_ms_mean"],
                p50=v["refit_ms_p50"], p99=v["refit_ms_p99"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ref", required=True, help="the PySINDy reference script of the thesis pipeline")
    ap.add_argument("--data", default=os.path.join(ROOT, "tests", "fixtures", "data"))
    ap.add_argument("--ref-impl", choices=["fast", "pysindy"], default="fast")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "obstacle_forecaster"))
    ap.add_argument("--only", help="run only labels containing this text")
    a = ap.parse_args()
    if not os.path.exists(a.bin):
        sys.exit(f"{a.bin} not found: build it with `cargo build --release --bin obstacle_forecaster`")
    py = venv_python()
    ref = os.path.abspath(a.ref)
    print(f"reference: {os.path.basename(ref)} (--impl {a.ref_impl}, PySINDy 2.1.0); "
          f"ours: obstacle_forecaster eval --method wsindy")
    hdr = f"{'run':<20} {'ref rmse':>9} {'our rmse':>9} {'ref cyc':>7} {'our cyc':>7} {'ref empty':>9} {'our empty':>9} " \
          f"{'ref ms/cyc':>10} {'our ms/cyc':>10} {'ratio':>8} {'ref p50':>8} {'our p50':>8} {'p50 ratio':>9}"
    print(hdr)
    ratios, ratios50 = [], []
    for label, path, preset, protocol, unit, noise in RUNS:
        if a.only and a.only not in label:
            continue
        path = locate(a.data, path)
        if path is None:
            print(f"{label:<20} skipped: file not in {a.data}", flush=True)
            continue
        r = run_ref(py, ref, path, preset, noise, a.ref_impl)
        o = run_ours(a.bin, path, protocol, unit, noise)
        ratio = r["ms"] / o["ms"] if o["ms"] else float("nan")
        ratio50 = r["p50"] / o["p50"] if o["p50"] else float("nan")
        ratios.append(ratio)
        ratios50.append(ratio50)
        print(f"{label:<20} {r['rmse']:>9.4g} {o['rmse']:>9.4g} {r['cycles']:>7} {o['cycles']:>7} {r['empty']:>9} "
              f"{o['empty']:>9} {r['ms']:>10.1f} {o['ms']:>10.3f} {ratio:>7.0f}x {r['p50']:>8.0f} {o['p50']:>8.3f} "
              f"{ratio50:>8.0f}x", flush=True)
    for name, rs in (("mean", ratios), ("median (p50)", ratios50)):
        if rs:
            rs.sort()
            print(f"per-cycle speed ratio of the {name} times: min {rs[0]:.0f}x, median {rs[len(rs) // 2]:.0f}x "
                  f"(>= 1000x on every run: {'yes' if rs[0] >= 1000 else 'no'})")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Runs each hostile input of docs/hostile_inputs.md through the release binary and prints a
markdown table: wall time and peak resident memory of the process (GNU time), exit status and
the first line of the message.

    python3 scripts/hostile_cases.py [BIN] > table.md     (BIN: target/release/obstacle_forecaster)

Each case is killed after KILL_S seconds (exit "killed"); the inputs are generated into a
temporary folder, and the bit-flipped bag starts from tests/fixtures/hostile/projectile_0.mcap.
"""
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target/release/obstacle_forecaster")
KILL_S = 30.0


def circle(path, t):
    rows = ["t,x,y,z"]
    for i in range(400):
        a = i * 0.05
        rows.append("%r,%r,%r,1" % (t(i), math.cos(a), math.sin(a)))
    with open(path, "w") as f:
        f.write("\n".join(rows) + "\n")
    return path


def jump(gap):
    return lambda i: i * 0.05 + (gap if i >= 200 else 0.0)


def run(args, d):
    """(seconds, peak RSS MB, exit code or 'killed', first stderr/stdout line). GNU time measures
    the binary alone: a child forked from this script would inherit the script's own peak."""
    stats = os.path.join(d, "time.txt")
    p = subprocess.Popen(["/usr/bin/time", "-f", "%e %M", "-o", stats, BIN] + args,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        out, err = p.communicate(timeout=KILL_S)
        code = str(p.returncode)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        code = "killed"
    out, err = out.decode("utf-8", "replace"), err.decode("utf-8", "replace")
    try:
        secs, kb = open(stats).read().split()[-2:]
        dt, mb = float(secs), int(kb) / 1024.0
    except (OSError, ValueError):
        dt, mb = KILL_S, float("nan")
    msg = next((ln for ln in err.splitlines() if ln.strip()), "")
    if code == "0":
        first = next((ln for ln in out.splitlines() if ln.strip()), "")
        # nothing scored: the reason is on stderr
        msg = msg if " tracks 0 " in first + " " else first
    return dt, mb, code, msg


def params(path, body):
    with open(path, "w") as f:
        f.write("/**:\n  ros__parameters:\n" + body)
    return path


def cases(d):
    j = lambda name: os.path.join(d, name)  # noqa: E731
    gap = circle(j("gap1e9.csv"), jump(1e9))
    gap1000 = circle(j("gap1000.csv"), jump(1000.0))
    plain = circle(j("plain.csv"), lambda i: i * 0.05)
    future = circle(j("future.csv"), lambda i: 2147483647.0 if i == 200 else i * 0.05)
    with open(j("ids.csv"), "w") as f:
        f.write("t,id,x,y,z\n")
        for i in range(200_000):
            f.write("0,%d,1,2,3\n0.1,%d,1,2,3\n" % (i, i))
    with open(j("line40mb.csv"), "wb") as f:
        f.write(b"t,x,y,z\n0," + b"1" * 40_000_000 + b",2,3\n")
    with open(j("bytes.csv"), "wb") as f:
        f.write(b"t,x,y,z\n0,1,2,3\n0.1,1,\xfe,3\n")
    with open(j("dec.csv"), "w") as f:
        f.write("t,x,y,z\n3,1,2,3\n2,1,2,3\n1,1,2,3\n")
    with open(j("two.csv"), "w") as f:
        f.write("t,x,y,z\n0,1,2,3\n0.1,1,2,3\n")
    deep = j("deep.yaml")
    with open(deep, "w") as f:
        f.write("[" * 200_000 + "]" * 200_000 + "\n")
    million = params(j("million.yaml"), "    obstacle_topics: [%s]\n"
                     % ", ".join("'/o%d/pose'" % i for i in range(1_000_000)))
    frame50 = params(j("frame50mb.yaml"), "    obstacle_topics: ['/a/pose']\n"
                     "    path_frame_override: '%s'\n" % ("f" * 50_000_000))
    yes = params(j("yes.yaml"), "    obstacle_topics: ['/a/pose']\n    publish_markers: yes\n")

    def bag(csv):
        out = csv[:-4] + ".bag"
        subprocess.run([BIN, "convert", csv, "--out", out, "--overwrite"], check=True,
                       stdout=subprocess.DEVNULL)
        return out

    flip = j("flip.mcap")
    with open(os.path.join(ROOT, "tests/fixtures/hostile/projectile_0.mcap"), "rb") as f:
        b = bytearray(f.read())
    b[5052] ^= 1 << 1
    with open(flip, "wb") as f:
        f.write(bytes(b))
    missing = bag(circle(j("missing.csv"), lambda i: i * 0.05))
    mcap = [n for n in os.listdir(missing) if n.endswith(".mcap")][0]
    os.rename(os.path.join(missing, mcap), os.path.join(missing, "renamed.mcap"))

    return [
        ("eval, 400 rows, time jumps 1e9 s halfway", ["eval", gap, "--method", "cv-kf"]),
        ("eval thesis-gazebo, same file", ["eval", gap, "--method", "cv-kf", "--protocol", "thesis-gazebo"]),
        ("eval thesis-gazebo, 400 rows, 1000 s gap (wsindy)", ["eval", gap1000, "--protocol", "thesis-gazebo"]),
        ("eval, 200k distinct ids", ["eval", j("ids.csv"), "--method", "hold"]),
        ("eval, one 40 MB line", ["eval", j("line40mb.csv")]),
        ("eval, a non-UTF-8 byte", ["eval", j("bytes.csv")]),
        ("eval, decreasing time", ["eval", j("dec.csv"), "--method", "hold"]),
        ("eval, two rows", ["eval", j("two.csv"), "--method", "hold"]),
        ("replay, a stamp at sec 2147483647", ["replay", "--fast", bag(future)]),
        ("replay, stamps jump 0 → 1e9 s", ["replay", "--fast", bag(gap)]),
        ("replay, one bit flipped in a committed bag", ["replay", "--fast", flip]),
        ("replay, metadata names a missing .mcap", ["replay", "--fast", missing]),
        ("replay -p prediction_period:=1e-300", ["replay", "--fast", bag(plain), "--ros-args", "-p",
                                                "prediction_period:=1e-300"]),
        ("run --check, YAML nested 200k levels", ["run", "--check", "--params-file", deep]),
        ("replay --params-file, same", ["replay", "--fast", bag(plain), "--params-file", deep]),
        ("eval --config, same", ["eval", plain, "--config", deep]),
        ("run --check, a million obstacle_topics", ["run", "--check", "--params-file", million]),
        ("run --check, 50 MB path_frame_override", ["run", "--check", "--params-file", frame50]),
        ("run --check, publish_markers: yes", ["run", "--check", "--params-file", yes]),
    ]


def main():
    with tempfile.TemporaryDirectory() as d:
        rows = cases(d)
        print("| case | s | peak MB | exit | first line of the message |")
        print("|---|---|---|---|---|")
        for name, args in rows:
            dt, mb, code, msg = run(args, d)
            msg = msg.replace(d + "/", "").replace("|", "\\|")
            if len(msg) > 110:
                msg = msg[:107] + "…"
            print("| %s | %.2f | %.0f | %s | %s |" % (name, dt, mb, code, msg))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes the steady-motion family: trajectories whose motion is steady (an autonomous ODE the
weak fit can identify), with sensor noise, stamp jitter and dropouts, as `t,x,y,z` CSV files.

Usage: scripts/steady_family.py OUT_DIR [--seed N]

Each seed draws its own parameters from the ranges below, so seeds are disjoint sets of
trajectories: the tuning set uses seed 1, the validation set seed 2 (scripts/steady_table.sh,
docs/steady_family.md). Standard library only.

Kinds (one file each, named KIND.csv):
- circle: radius 1-10 m, 0.3-1 rad/s, horizontal, 30 s
- helix: a circle (radius 1-5 m, 0.3-1 rad/s) climbing 0.1-0.5 m/s, 30 s
- fig8: Lissajous 1:2 (amplitudes 1-5 m, 0.3-0.8 rad/s), 30 s
- spiral: a circle whose radius grows 0.05-0.2 m/s from 1-3 m, 0.3-1 rad/s, 30 s
- damped: damped oscillation in x-y (2-D, 0.5-1.5 rad/s, damping ratio 0.02-0.1), 30 s
- ballistic: a short throw (speed 15-25 m/s, 40-70 degrees, 2-5 s of flight) to its launch height, g = 9.81
- line: straight line at 0.5-3 m/s, 30 s
Noise: Gaussian, 5-10 mm per axis; rate 10-100 Hz; stamp jitter: 0-2 ms (the recorded stamp is the
nominal one, the position is taken at the jittered instant); dropouts: 1 % of the samples.
"""
import argparse
import math
import os
import random


def kinds(rng):
    u = rng.uniform

    def circle():
        r, w = u(1, 10), u(0.3, 1.0)
        return 30.0, lambda t: (r * math.cos(w * t), r * math.sin(w * t), 1.0)

    def helix():
        r, w, c = u(1, 5), u(0.3, 1.0), u(0.1, 0.5)
        return 30.0, lambda t: (r * math.cos(w * t), r * math.sin(w * t), 1.0 + c * t)

    def fig8():
        a, b, w = u(1, 5), u(1, 5), u(0.3, 0.8)
        return 30.0, lambda t: (a * math.sin(w * t), b * math.sin(2 * w * t), 1.0)

    def spiral():
        r0, g, w = u(1, 3), u(0.05, 0.2), u(0.3, 1.0)
        return 30.0, lambda t: ((r0 + g * t) * math.cos(w * t), (r0 + g * t) * math.sin(w * t), 1.0)

    def damped():
        w0, z, a = u(0.5, 1.5), u(0.02, 0.1), u(1, 3)
        wd = w0 * math.sqrt(1 - z * z)
        return 30.0, lambda t: (a * math.exp(-z * w0 * t) * math.cos(wd * t),
                                0.5 * a * math.exp(-z * w0 * t) * math.sin(wd * t), 1.0)

    def ballistic():
        v, ang = u(15, 25), math.radians(u(40, 70))
        vx, vz = v * math.cos(ang), v * math.sin(ang)
        t_end = 2 * vz / 9.81
        return t_end, lambda t: (vx * t, 0.3 * vx * t, vz * t - 0.5 * 9.81 * t * t)

    def line():
        sp, hd = u(0.5, 3), u(0, 2 * math.pi)
        return 30.0, lambda t: (sp * math.cos(hd) * t, sp * math.sin(hd) * t, 1.0)

    return [("circle", circle), ("helix", helix), ("fig8", fig8), ("spiral", spiral),
            ("damped", damped), ("ballistic", ballistic), ("line", line)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    os.makedirs(a.out, exist_ok=True)
    for name, make in kinds(rng):
        dur, f = make()
        hz = rng.uniform(10, 100)
        noise = rng.uniform(0.005, 0.010)
        jitter = rng.uniform(0, 0.002)
        path = os.path.join(a.out, f"{name}.csv")
        with open(path, "w") as out:
            out.write("t,x,y,z\n")
            n = int(dur * hz)
            for k in range(n + 1):
                t = k / hz
                if k > 0 and rng.random() < 0.01:
                    continue
                p = f(min(dur, max(0.0, t + rng.uniform(-jitter, jitter))))
                x, y, z = (c + rng.gauss(0, noise) for c in p)
                out.write(f"{t:.6f},{x:.6f},{y:.6f},{z:.6f}\n")
        print(f"{path}: {dur:.1f} s at {hz:.1f} Hz, noise {noise*1000:.1f} mm, jitter {jitter*1000:.1f} ms")


if __name__ == "__main__":
    main()
